"""The small moves off the graph, made in a kinematic world (the paper's "small moves off the graph").

At a node, the agent moves each joint by +delta and -delta in turn and observes where its palm appears,
with the palm marker held, as when the graph is built. The central differences of its own palm centres
give J-hat (7x3, the paper's layout), with errors of second order in delta instead of the neighbourhood's
first-order curvature over ~1 rad. It costs 14 moves and frames per node. Exp 13 also looks at its
finger line there (`finger_line`), and its moves off the graph obey the robot's own collision avoidance
(`moves_to`): the world here holds the arm's percepts, not its contacts, and the kinematic world would
otherwise let the arm pass through the robot's own body.
"""
from collections.abc import Callable

import numpy as np

from pps_drake.agent.jacobian import central_difference_jacobian, scaled_centers
from pps_drake.agent.perception import HandPercept, SelfColorModel, finger_line, perceive_hand
from pps_drake.config import RunConfig
from pps_drake.sim.ground_truth import GroundTruth
from pps_drake.sim.world import build_world

HAND_CACHE = 4096  # hand percepts kept by `SmallMoveProber.hand` (a grown node's each; about 20 kB apiece)
SIGHT_CACHE = 65536  # palm centres and finger lines kept by `SmallMoveProber.sight` (about 300 bytes apiece)
MOVES_CACHE = 65536  # answers kept by `SmallMoveProber.moves_to`


def remembered(cache: dict, q: np.ndarray, limit: int, look: Callable[[], object]) -> object:
    """What `look()` sees at configuration q, looked at once: kept in `cache` by q's angles, the oldest
    entry giving way once `limit` are kept."""
    key = np.asarray(q, float).tobytes()
    if key not in cache:
        if len(cache) >= limit:
            del cache[next(iter(cache))]
        cache[key] = look()
    return cache[key]


class SmallMoveProber:
    """Makes the probing moves in the kinematic world (with the marker) and perceives the palm centre."""

    def __init__(self, config: RunConfig, self_model: SelfColorModel, scale: float):
        self.world = build_world(config.world.for_babbling())
        self.context = self.world.create_context()
        self.model, self.perception, self.scale = self_model, config.perception, scale
        self._world_config, self._robot = config.world, None
        self.frames = 0
        self._hands: dict[bytes, HandPercept] = {}  # the hand seen at q, which nothing here changes
        self._sights: dict[bytes, tuple[np.ndarray, np.ndarray]] = {}  # the palm centre and finger line seen at q
        self._moves: dict[bytes, bool] = {}  # whether the robot goes to q

    def _look(self, q: np.ndarray) -> tuple[HandPercept, np.ndarray]:
        self.world.place(self.context, q)
        rgb = self.world.port("color_image").Eval(self.context).data[:, :, :3]
        depth = np.array(self.world.port("depth_image").Eval(self.context).data[:, :, 0])
        self.frames += 1
        return perceive_hand(np.array(rgb), depth, self.model, self.perception), depth

    def sight(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The palm centre (u, v, d) and the finger line (scaled, `perception.finger_line`) the agent sees at
        q. This world holds no blocks, so they depend on q alone: each q is looked at once (a plan's rolls
        and servo come back to configurations that it, or an earlier plan, looked at), `SIGHT_CACHE` at most."""
        def look() -> tuple[np.ndarray, np.ndarray]:
            hand, depth = self._look(q)
            return hand.palm_center.copy(), finger_line(hand, depth, self.scale)
        palm, line = remembered(self._sights, q, SIGHT_CACHE, look)
        return palm.copy(), line.copy()

    def observe(self, q: np.ndarray) -> np.ndarray:
        return scaled_centers(self.sight(q)[0], self.scale)

    def hand(self, q: np.ndarray) -> HandPercept:
        """The hand percept the agent sees at q. This world holds no blocks, so it depends on q alone: it is
        looked at once per q (Exp 13 asks again for every grown node at every attempt), `HAND_CACHE` at most."""
        return remembered(self._hands, q, HAND_CACHE, lambda: self._look(q)[0])

    def finger_line(self, q: np.ndarray) -> np.ndarray:
        """The finger line the agent sees at q (scaled (u, v, d), `perception.finger_line`)."""
        return self.sight(q)[1]

    def moves_to(self, q: np.ndarray) -> bool:
        """Whether the robot goes to q when the agent asks it to: its controller's collision avoidance (as
        Baxter's own does, from the manufacturer's model that babbling's checks use) refuses a configuration
        in which the arm meets the robot's body, its links, torso or pedestal. It knows nothing of the
        table or the blocks. The agent learns only that the move was refused, as its proprioception would
        show the arm stopped."""
        if self._robot is None:
            self._robot = GroundTruth(self._world_config)
        return remembered(self._moves, q, MOVES_CACHE, lambda: self._robot.self_collision_free(q))

    def jacobian(self, q: np.ndarray, delta: float = 0.05, one_sided: bool = False) -> np.ndarray:
        return central_difference_jacobian(np.asarray(q, float), self.observe, delta, one_sided)
