"""Motion planning: OMPL over the scene graph's configuration space, inverse kinematics,
validity checking, path simplification and time parametrization."""
