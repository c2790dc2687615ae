// Per-object transforms. The model-view matrix is formed on the CPU in float64, so positions
// arrive relative to the camera (no float32 cancellation for scenes far from the origin).
uniform mat4 u_modelview;
uniform mat3 u_normal_matrix;   // inverse-transpose of the model-view's upper 3×3, times c > 0
uniform mat4 u_projection;

in vec3 in_position;
in vec3 in_normal;
