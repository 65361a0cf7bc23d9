"""Render labels: which label image value belongs to which body (for checks and scoring, never the agent)."""


def visual_labels(world, body) -> list[int]:
    """The render labels of a body's visual geometries (as the label image shows them)."""
    inspector = world.scene_graph.model_inspector()
    return [int(inspector.GetPerceptionProperties(g).GetProperty("label", "id"))
            for g in world.plant.GetVisualGeometriesForBody(body)]


def visual_label(world, body) -> int:
    """The render label of a body with a single visual geometry."""
    (label,) = visual_labels(world, body)
    return label

