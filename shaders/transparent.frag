// glTF alpha BLEND surfaces (effects/transparent.py): lit without AO, premultiplied.
// Inputs from gbuffer.vert: view-space position and normal, uv, linear RGBA colour.
// Output: premultiplied linear colour and coverage alpha (blended "over" by the pass).
#include "lib/frame_uniforms.glsl"
#include "lib/geometric_normal.glsl"

in vec3 v_view_position;
in vec3 v_view_normal;
in vec2 v_uv;
in vec4 v_color;

uniform sampler2D u_base_color;
uniform vec2 u_mirror_scale;  // 0.5 on a MIRRORED_REPEAT axis (its texture is a mirror tile)
uniform vec3 u_light_dir;
uniform float u_ambient;
uniform float u_key;

out vec4 out_color;

void main() {
    vec3 n = geometric_normal(v_view_normal, v_view_position);
    if (!gl_FrontFacing) {
        n = -n;
    }
    vec2 uv = v_uv * u_mirror_scale;
    // explicit derivatives, as this pass has always sampled: llvmpipe's implicit ones pick
    // other mip levels here (up to 29/255 apart on a minified quad)
    vec4 albedo = v_color * textureGrad(u_base_color, uv, dFdx(uv), dFdy(uv));
    vec3 lit = albedo.rgb * (u_ambient + u_key * max(dot(n, u_light_dir), 0.0));
    out_color = vec4(lit * albedo.a, albedo.a);
}
