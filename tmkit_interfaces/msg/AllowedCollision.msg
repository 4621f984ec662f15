# A pair of frames whose contact is ignored in collision checking (TMKit `allow_collision`,
# SRDF `disable_collisions`). The pair is unordered.
string frame_a
string frame_b
