"""The scene node: loads the scene, publishes the scene graph, /tf, /tf_static,
/robot_description and markers, and serves reparents.
"""
