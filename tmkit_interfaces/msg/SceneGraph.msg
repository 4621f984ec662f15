# The whole scene graph: frames, allowed collisions and the configuration variables, as
# served by the scene node. Published latched (transient local); each change bumps `revision`.

std_msgs/Header header               # stamp: time of this revision; frame_id: the global root frame
uint64 revision                      # increases by one with every change (reparent, reset, load)

Frame[] frames                       # every frame; a parent always comes before its children
AllowedCollision[] allowed_collisions

string[] variables                   # every configuration variable, in the order of `default_configuration`
float64[] default_configuration      # start value of each variable, rad or m

string[] source_files                # the files the scene was loaded from, in order (for provenance)
