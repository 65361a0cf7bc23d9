"""The PPS graph (paper section 3): nodes are joint angles with the stored hand percept; edges are safe
motions. Paths, the mu_e edge heuristic, swept-edge masks, fast intersection queries, and one file.

The file is a NumPy .npz archive with these arrays (N nodes, E edges, H x W images, B = ceil(H*W/8)):

    schema            "pps_drake.graph/1"
    q                 (N, 7) float64   joint angles s0 s1 e0 e1 w0 w1 w2 (rad)
    aperture          (N,) float64     gripper aperture at the node (percent open)
    edges             (E, 2) int64     node indices i < j; the first N-1 are the babbling chain
    n_chain_edges     ()               N-1
    home              ()               index of the home node n_h (0)
    palm_masks        (N, B) uint8     packed palm masks p_i (np.packbits, row-major)
    hand_masks        (N, B) uint8     packed hand masks h_i
    palm_depth_range  (N, 2) float32   D(p_i) = [min, max] depth (m); nan where the palm was not seen
    hand_depth_range  (N, 2) float32   D(h_i)
    palm_center       (N, 3) float64   c^p_i = (u, v, d): pixels, pixels, metres; nan where not seen
    hand_center       (N, 3) float64   c^h_i
    image_shape       (2,) int64       (H, W)
    home_rgb          (H, W, 3) uint8  the percept at the home node in the empty scene (colour)
    home_depth        (H, W) float32   ... and its depth (m)
    self_moved, self_stayed, self_ratio   the agent's learned self-colour model
    meta              ()  str (JSON)   seed, the run's config (YAML), rejection counts, wall time
"""
import io
import json
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra
from scipy.spatial import cKDTree

from pps_drake.agent.perception import SelfColorModel, ranges_meet, swept_area, unpack_masks
from pps_drake.errors import PpsError
from pps_drake.fileio import write_atomic

SCHEMA = "pps_drake.graph/1"


class GraphFileError(PpsError):
    """A graph file is missing, truncated, corrupt or not a pps_drake graph."""


def edge_lengths(q: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """||q_i - q_j||_2 for each edge (eq. 5)."""
    return np.linalg.norm(q[edges[:, 0]] - q[edges[:, 1]], axis=1)


def chain_edges(n: int) -> np.ndarray:
    return np.column_stack([np.arange(n - 1), np.arange(1, n)]).astype(np.int64)


def heuristic_edges(q: np.ndarray, threshold: float, existing: np.ndarray) -> np.ndarray:
    """All pairs i < j with d(n_i, n_j) < threshold that are not already edges (section 3.1, the mu_e rule).

    A KD-tree query over the nodes' joint angles, not a double loop.
    """
    pairs = cKDTree(q).query_pairs(r=threshold, output_type="ndarray").astype(np.int64)
    if len(pairs) == 0:
        return np.zeros((0, 2), np.int64)
    pairs = np.sort(pairs, axis=1)
    pairs = pairs[np.linalg.norm(q[pairs[:, 0]] - q[pairs[:, 1]], axis=1) < threshold]  # strictly less
    n = len(q)
    existing_keys = set((np.sort(existing, axis=1) @ np.array([n, 1])).tolist())
    keys = pairs @ np.array([n, 1])
    keep = np.fromiter((k not in existing_keys for k in keys.tolist()), bool, len(keys))
    pairs = pairs[keep]
    return pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))]


@dataclass
class PPSGraph:
    q: np.ndarray
    aperture: np.ndarray
    edges: np.ndarray
    n_chain_edges: int
    home: int
    palm_masks: np.ndarray
    hand_masks: np.ndarray
    palm_depth_range: np.ndarray
    hand_depth_range: np.ndarray
    palm_center: np.ndarray
    hand_center: np.ndarray
    image_shape: tuple[int, int]
    self_model: SelfColorModel
    home_rgb: np.ndarray
    home_depth: np.ndarray
    meta: dict = field(default_factory=dict)
    _adjacency: csr_matrix | None = field(default=None, repr=False, compare=False)
    _hand_hulls: tuple | None = field(default=None, repr=False, compare=False)

    # ---- construction -------------------------------------------------------------------------------
    @classmethod
    def from_babbling(cls, q, aperture, percepts: dict, image_shape, self_model, meta=None, *, home_rgb,
                      home_depth) -> "PPSGraph":
        """The chain of babbled nodes plus every pair closer than the mean chain edge length mu_e."""
        q = np.asarray(q, float)
        chain = chain_edges(len(q))
        mu_e = float(edge_lengths(q, chain).mean()) if len(chain) else 0.0
        edges = np.vstack([chain, heuristic_edges(q, mu_e, chain)]) if len(chain) else chain
        return cls(q=q, aperture=np.asarray(aperture, float), edges=edges, n_chain_edges=len(chain), home=0,
                   image_shape=tuple(int(x) for x in image_shape), self_model=self_model, meta=dict(meta or {}),
                   home_rgb=np.asarray(home_rgb, np.uint8), home_depth=np.asarray(home_depth, np.float32), **percepts)

    @property
    def n_nodes(self) -> int:
        return len(self.q)

    @property
    def lengths(self) -> np.ndarray:
        return edge_lengths(self.q, self.edges)

    @property
    def mean_chain_edge_length(self) -> float:
        """mu_e: the mean length of the babbling chain's edges."""
        return float(self.lengths[: self.n_chain_edges].mean())

    # ---- paths --------------------------------------------------------------------------------------
    def adjacency(self) -> csr_matrix:
        """Symmetric sparse matrix of edge lengths."""
        if self._adjacency is None:
            n, w = self.n_nodes, self.lengths
            i, j = self.edges[:, 0], self.edges[:, 1]
            self._adjacency = csr_matrix((np.concatenate([w, w]), (np.concatenate([i, j]), np.concatenate([j, i]))),
                                         shape=(n, n))
        return self._adjacency

    def neighbors(self, i: int) -> np.ndarray:
        """N(n_i): the nodes joined to n_i by an edge."""
        row = self.adjacency()[i]
        return np.sort(row.indices)

    def shortest_path(self, start: int, goal: int) -> list[int]:
        """Node indices of the shortest path by edge length (empty if unreachable)."""
        distances, predecessors = dijkstra(self.adjacency(), indices=start, return_predecessors=True)
        if not np.isfinite(distances[goal]):
            return []
        path = [goal]
        while path[-1] != start:
            path.append(int(predecessors[path[-1]]))
        return path[::-1]

    def shortest_paths_from(self, start: int) -> tuple[np.ndarray, np.ndarray]:
        """(distances, predecessors) from one node to all: one Dijkstra for many goals."""
        return dijkstra(self.adjacency(), indices=start, return_predecessors=True)

    # ---- percepts -----------------------------------------------------------------------------------
    def palm_mask(self, i: int) -> np.ndarray:
        return unpack_masks(self.palm_masks[i], self.image_shape)[0]

    def hand_mask(self, i: int) -> np.ndarray:
        return unpack_masks(self.hand_masks[i], self.image_shape)[0]

    def hand_hulls(self) -> tuple[list[np.ndarray | None], np.ndarray]:
        """Each stored hand mask's convex hull, as its vertices (K, 2) of (u, v) pixels (None where the hand
        was unseen), and the hulls' boxes (N, 4: u and v minima, then maxima; NaN where unseen). The hull
        of two nodes' hulls outlines their swept-edge mask s_ij."""
        if self._hand_hulls is None:
            hulls, boxes = [], np.full((self.n_nodes, 4), np.nan)
            for i, mask in enumerate(unpack_masks(self.hand_masks, self.image_shape)):
                points = cv2.findNonZero(mask.astype(np.uint8))
                hulls.append(None if points is None else cv2.convexHull(points).reshape(-1, 2))
                if points is not None:
                    boxes[i] = np.r_[hulls[-1].min(axis=0), hulls[-1].max(axis=0)]
            self._hand_hulls = (hulls, boxes)
        return self._hand_hulls

    def swept_edge(self, i: int, j: int) -> tuple[np.ndarray, np.ndarray]:
        """s_ij, the area swept moving between n_i and n_j (convex hull of both hand masks), and its depth
        range [min of both minima, max of both maxima] (section 4.1.1)."""
        return swept_area(self.hand_mask(i), self.hand_depth_range[i], self.hand_mask(j), self.hand_depth_range[j])

    def intersecting_nodes(self, mask: np.ndarray, depth_range: np.ndarray, kind: str = "palm") -> dict:
        """For every node at once: does its stored mask meet `mask`, and its depth range meet `depth_range`?

        Returns boolean arrays `mask` and `depth` (N,). Works on the packed masks: one AND over N x B bytes.
        """
        packed = self.palm_masks if kind == "palm" else self.hand_masks
        ranges = self.palm_depth_range if kind == "palm" else self.hand_depth_range
        target = np.packbits(np.asarray(mask, bool).reshape(-1))
        meets_mask = np.bitwise_and(packed, target).any(axis=1)
        meets_depth = ranges_meet(ranges, depth_range)
        return {"mask": meets_mask, "depth": meets_depth}

    # ---- summary ------------------------------------------------------------------------------------
    def summary(self) -> dict:
        n, lengths = self.n_nodes, self.lengths
        mu_e = self.mean_chain_edge_length
        degree = np.bincount(self.edges.ravel(), minlength=n)
        complete = n * (n - 1) // 2
        return {
            "nodes": n,
            "chain_edges": int(self.n_chain_edges),
            "chain_edges_shorter_than_mean": int(np.sum(lengths[: self.n_chain_edges] < mu_e)),
            "heuristic_edges_added": int(len(self.edges) - self.n_chain_edges),
            "total_edges": int(len(self.edges)),
            "mean_chain_edge_length": mu_e,
            "complete_graph_edges": int(complete),
            "complete_graph_fraction": float(len(self.edges) / complete) if complete else 0.0,
            "degree_percentiles_10_50_90": np.percentile(degree, [10, 50, 90]).tolist(),
            "nodes_with_fewer_than_7_neighbours": int(np.sum(degree < 7)),
            "nodes_with_palm_seen": int(np.sum(np.isfinite(self.palm_center).all(axis=1))),
            "joint_spread_fraction_of_range": self.joint_spread(),
            "rejections": self.meta.get("rejections", {}),
            "wall_seconds": self.meta.get("wall_seconds"),
        }

    def joint_spread(self) -> list[float] | None:
        """Per joint: the 5-95 percentile span of the nodes' angles over the joint's range (where they lie)."""
        if "joint_lower" not in self.meta:
            return None
        span = np.percentile(self.q, 95, axis=0) - np.percentile(self.q, 5, axis=0)
        return (span / (np.array(self.meta["joint_upper"]) - np.array(self.meta["joint_lower"]))).round(3).tolist()

    # ---- the file -----------------------------------------------------------------------------------
    def save(self, path: str | Path) -> Path:
        arrays = {"schema": np.array(SCHEMA), "q": self.q, "aperture": self.aperture, "edges": self.edges,
                  "n_chain_edges": np.array(self.n_chain_edges), "home": np.array(self.home),
                  "palm_masks": self.palm_masks, "hand_masks": self.hand_masks,
                  "palm_depth_range": self.palm_depth_range.astype(np.float32),
                  "hand_depth_range": self.hand_depth_range.astype(np.float32),
                  "palm_center": self.palm_center, "hand_center": self.hand_center,
                  "image_shape": np.array(self.image_shape), "meta": np.array(json.dumps(self.meta)),
                  "home_rgb": self.home_rgb, "home_depth": self.home_depth,
                  **self.self_model.to_arrays()}
        buffer = io.BytesIO()
        np.savez_compressed(buffer, **arrays)
        return write_atomic(path, buffer.getvalue())

    @classmethod
    def load(cls, path: str | Path) -> "PPSGraph":
        arrays = read_archive(path, SCHEMA)
        n = len(arrays["q"])
        shape = tuple(int(x) for x in arrays["image_shape"])
        expected = {"q": (n, 7), "aperture": (n,), "palm_masks": (n, (shape[0] * shape[1] + 7) // 8),
                    "hand_masks": (n, (shape[0] * shape[1] + 7) // 8), "palm_depth_range": (n, 2),
                    "hand_depth_range": (n, 2), "palm_center": (n, 3), "hand_center": (n, 3),
                    "home_rgb": (*shape, 3), "home_depth": shape}
        for key, want in expected.items():
            if arrays[key].shape != want:
                raise GraphFileError(f"graph file {path}: '{key}' has shape {arrays[key].shape}, expected {want}")
        edges = arrays["edges"].astype(np.int64)
        if edges.ndim != 2 or edges.shape[1] != 2 or (edges.size and (edges.min() < 0 or edges.max() >= n)):
            raise GraphFileError(f"graph file {path}: 'edges' must be (E, 2) indices of its {n} nodes")
        meta = check_values(path, arrays, n, len(edges))
        return cls(q=arrays["q"], aperture=arrays["aperture"], edges=edges,
                   n_chain_edges=int(arrays["n_chain_edges"]), home=int(arrays["home"]),
                   palm_masks=arrays["palm_masks"], hand_masks=arrays["hand_masks"],
                   palm_depth_range=arrays["palm_depth_range"].astype(float),
                   hand_depth_range=arrays["hand_depth_range"].astype(float),
                   palm_center=arrays["palm_center"], hand_center=arrays["hand_center"], image_shape=shape,
                   self_model=SelfColorModel.from_arrays(arrays), home_rgb=arrays["home_rgb"],
                   home_depth=arrays["home_depth"], meta=meta)


REQUIRED = ("q", "aperture", "edges", "n_chain_edges", "home", "palm_masks", "hand_masks", "palm_depth_range",
            "hand_depth_range", "palm_center", "hand_center", "image_shape", "home_rgb", "home_depth", "meta",
            "self_moved", "self_stayed", "self_ratio")


def check_values(path, arrays: dict, n: int, n_edges: int) -> dict:
    """The values a graph file must hold beyond its shapes (finite angles within the stored joint limits,
    indices in range, apertures in 0..100 %, no infinite percept); its metadata, parsed. One line if not."""
    def bad(what: str) -> GraphFileError:
        return GraphFileError(f"graph file {path}: {what}")
    try:
        meta = json.loads(str(arrays["meta"]))
    except ValueError:
        raise bad("'meta' is not valid JSON") from None
    if not isinstance(meta, dict):
        raise bad("'meta' is not a JSON object")
    q, aperture = arrays["q"], arrays["aperture"]
    if n < 1:
        raise bad("it has no nodes")
    if not (np.isfinite(q).all() and np.isfinite(aperture).all()):
        raise bad("'q' or 'aperture' holds a value that is not finite")
    if ((aperture < 0) | (aperture > 100)).any():
        raise bad("'aperture' must lie within 0..100 %")
    if not 0 <= int(arrays["home"]) < n:
        raise bad(f"'home' is {int(arrays['home'])}, not a node index (0..{n - 1})")
    if not 0 <= int(arrays["n_chain_edges"]) <= n_edges:
        raise bad(f"'n_chain_edges' is {int(arrays['n_chain_edges'])}, but the file holds {n_edges} edges")
    if "joint_lower" in meta and "joint_upper" in meta:
        lower, upper = np.array(meta["joint_lower"], float), np.array(meta["joint_upper"], float)
        if lower.shape != (7,) or upper.shape != (7,):
            raise bad("the stored joint limits are not 7 values each")
        outside = np.flatnonzero(((q < lower - 1e-9) | (q > upper + 1e-9)).any(axis=1))
        if len(outside):
            raise bad(f"{len(outside)} nodes (the first: {outside[0]}) lie outside the stored joint limits")
    for key in ("palm_depth_range", "hand_depth_range", "palm_center", "hand_center"):
        if np.isinf(arrays[key]).any():  # NaN is allowed: the palm was not seen there
            raise bad(f"'{key}' holds an infinite value")
    return meta


def read_archive(path: str | Path, schema: str, required=REQUIRED) -> dict:
    """All arrays of a pps_drake .npz file, or a one-line GraphFileError saying what is wrong with it."""
    path = Path(path)
    if not path.is_file():
        raise GraphFileError(f"graph file not found: {path}")
    try:
        with np.load(path, allow_pickle=False) as archive:
            arrays = {k: archive[k] for k in archive.files}
    except (zipfile.BadZipFile, EOFError, OSError, ValueError) as e:
        raise GraphFileError(f"graph file {path} is truncated or corrupt ({type(e).__name__})") from None
    found = str(arrays["schema"]) if "schema" in arrays else None
    if found != schema:
        raise GraphFileError(f"{path} is not a pps_drake graph file (schema {found!r}, expected {schema!r})")
    missing = [k for k in required if k not in arrays]
    if missing:
        raise GraphFileError(f"graph file {path} lacks {', '.join(missing)}")
    return arrays
