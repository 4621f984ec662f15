"""The ``tmkit`` command line. The only part of the package that may start ROS parts
(for the commands that need them: ``launch``, and the graph-driving ``demo``)."""
