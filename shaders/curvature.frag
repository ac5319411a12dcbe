// Curvature pass: principal curvatures per pixel from the G-buffer (lib/curvature.glsl).
// Inputs: u_depth (linear depth, 0 = background), u_normal (view-space normal).
// Output: RG32F (k_max, k_min) in 1/world units, positive = concave; (0, 0) on the background;
// NO_CURVATURE in both channels where a pixel has no neighbour on its surface along some axis.
// Follows the first pass of Hattori, Kubo and Morishima (GRAPP 2012), estimated in screen space.
#include "lib/frame_uniforms.glsl"
#include "lib/curvature.glsl"

out vec2 out_curvature;

void main() {
    out_curvature = principal_curvatures(gl_FragCoord.xy * u_viewport.zw);
}
