"""The robot model: the kinematic tree of a prototype, its URDFs, inspection and pictures."""
