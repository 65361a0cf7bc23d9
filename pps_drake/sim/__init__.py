"""The simulated world and what Drake knows of it: the models and their package map, the camera, the
Palmar beam and reflex, the world's Diagram, Drake's ground truth (kinematics, projection, collisions),
contacts, render labels, scene-setting inverse kinematics, and the small-move prober.

The agent never imports this package; it builds the agent's LeafSystem into the Diagram.
"""
