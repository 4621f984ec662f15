# One piece of geometry attached to a scene-graph frame (a TMKit `geometry { ... }` block,
# or a URDF <visual>/<collision> element).

# Shape kinds.
uint8 BOX = 0       # dimensions: [x, y, z] full edge lengths, m
uint8 SPHERE = 1    # dimensions: [radius], m
uint8 CYLINDER = 2  # dimensions: [height, radius], m; axis along the geometry's z
uint8 CONE = 3      # dimensions: [height, start_radius, end_radius], m; from z=0 up to z=height
uint8 GRID = 4      # dimensions: [x, y, delta_x, delta_y, thickness], m; a plate of cells
uint8 MESH = 5      # dimensions: empty; see mesh_uri and mesh_scale

uint8 shape                        # one of the shape kinds above
float64[] dimensions               # shape parameters, m (meaning per shape kind, above)
string mesh_uri                    # MESH only: file:// or package:// URI of the mesh file
float64[3] mesh_scale              # MESH only: scale factors along x, y, z (unitless; 1 = as stored)
string mesh_sha256                 # MESH only: hex SHA-256 of the mesh file (cache key); may be empty

geometry_msgs/Transform origin     # pose of the geometry in its frame (T_frame_geometry), m and unit quaternion

std_msgs/ColorRGBA color           # diffuse colour, each channel 0..1; a is the alpha (1 = opaque)
float32[3] specular                # specular colour r, g, b, each 0..1

bool visual                        # drawn in visualization and rendering
bool collision                     # used for collision checking in planning
bool no_shadow                     # casts no shadow when rendered

string[] types                     # the type set: names of classes the geometry `isa` (e.g. moveable, surface)
