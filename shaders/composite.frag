// Composite: the lit image (sRGB-encoded) or one debug view (display values) into the output
// target. Inputs, by view (effects/composite.py VIEWS): u_albedo (base colour rgb, (1 + key
// light cosine) / 2 in a, 0 = background: the lit view reads one texel for the surface, its key
// light and its coverage), u_ao or u_ao_raw (occlusion A), u_depth (linear depth in its
// DEPTH_CHANNEL, 0 = background: the views that have no coverage of their own), u_normal
// (normal xyz, depth in w), u_curvature (k_max, k_min in 1/world units, positive = concave),
// u_surface (glTF emissive RGB, baked occlusion in alpha; with HAS_SURFACE in the lit view),
// u_colormap (the view's colour map, 256 x 1 display values; effects/colormaps.py).
// Defines (from the view table): VIEW_<NAME> for every view and VIEW, the one shown; NO_AO: the
// frame has no AO effect, so the lit view reads no AO (A = 0).
// Pixels are addressed from v_uv, not gl_FragCoord: the output target may be drawn into a
// sub-rectangle of a window (the demo's viewport beside its panel), where gl_FragCoord counts
// from the window's corner while the buffers are the viewport's size.
#include "lib/frame_uniforms.glsl"
#include "lib/ao_power.glsl"

in vec2 v_uv;
out vec4 out_color;

uniform sampler2D u_depth;
uniform sampler2D u_albedo;
uniform sampler2D u_normal;
uniform sampler2D u_ao;
uniform sampler2D u_ao_raw;
uniform sampler2D u_curvature;
uniform sampler2D u_surface;  // glTF emissive RGB and baked occlusion (HAS_SURFACE, views)
uniform float u_baked_ao;
uniform sampler2D u_transparent;  // glTF BLEND surfaces: premultiplied RGB, coverage (HAS_TRANSPARENT)

uniform vec3 u_light_dir;
uniform float u_ambient;
uniform float u_key;
uniform float u_key_occlusion;
uniform float u_ao_power;
uniform sampler2D u_colormap;
uniform float u_curvature_scale;

// sRGB encoding. Above the linear toe, 1.055 c^(1/2.4) - 0.055 = 1.055 t^(5/3) - 0.055 with
// t = c^(1/4) in [0.237, 1] is a smooth function of t: a degree-6 least-squares polynomial in t
// (two square roots and six multiply-adds) is within 1.0e-5 of it, 0.003 of an 8-bit step, so
// the 8-bit image is that of the exact curve except where a value lies that close to a rounding
// boundary. pow() costs two transcendentals per channel, which a CPU rasteriser evaluates as
// polynomials of its own: it was a third of this pass on llvmpipe (docs/performance.md).
vec3 srgb_encode(vec3 c) {
    c = clamp(c, 0.0, 1.0);
    vec3 t = sqrt(sqrt(c));
    vec3 curve = (((((0.05033062 * t - 0.24899302) * t + 0.54850274) * t - 0.76551247) * t
                   + 1.32795596) * t + 0.14799923) * t - 0.06028223;
    return mix(c * 12.92, curve, step(0.0031308, c));
}

// The sky behind the model: a dark blue-grey gradient, lighter at the top.
vec3 sky() {
    return mix(vec3(0.035, 0.038, 0.045), vec3(0.16, 0.17, 0.19), v_uv.y);
}

// The colour map at coordinate t in [0, 1]: texel centres 0.5/N .. (N - 0.5)/N, so t = 0 and
// t = 1 are the map's two ends and linear filtering interpolates between its entries.
vec3 colormap(float t) {
    float n = float(textureSize(u_colormap, 0).x);
    return texture(u_colormap, vec2((clamp(t, 0.0, 1.0) * (n - 1.0) + 0.5) / n, 0.5)).rgb;
}

float occlusion(ivec2 px) {
#if VIEW == VIEW_AO_RAW
    return texelFetch(u_ao_raw, px, 0).r;
#else
    return texelFetch(u_ao, px, 0).r;
#endif
}

void main() {
    ivec2 px = ivec2(v_uv * u_viewport.xy);  // v_uv = (pixel + 1/2) / size at pixel centres
#if VIEW == VIEW_COMPOSITE
    vec4 surface_light = texelFetch(u_albedo, px, 0);
    vec3 c;
    if (surface_light.a <= 0.0) {  // the background
        c = sky();
    } else {
        vec3 albedo = surface_light.rgb;
        float n_dot_l = 2.0 * surface_light.a - 1.0;  // max(0, n.l) of the shading normal
#ifdef NO_AO
        float A = 0.0;  // the frame without AO reads none
#else
        float A = ao_with_power(1.0 - occlusion(px), u_ao_power);  // the contrast shown
#endif
        float baked = 1.0;
        vec3 emitted = vec3(0.0);
#ifdef HAS_SURFACE
        vec4 surface = texelFetch(u_surface, px, 0);
        baked = mix(1.0, surface.a, u_baked_ao);
        emitted = surface.rgb;
#endif
        c = albedo * (u_ambient * (1.0 - A) * baked + u_key * (1.0 - u_key_occlusion * A) * n_dot_l)
            + emitted;
    }
#ifdef HAS_TRANSPARENT
    vec4 over = texelFetch(u_transparent, px, 0);  // premultiplied "over" the opaque image
    c = c * (1.0 - over.a) + over.rgb;
#endif
    out_color = vec4(srgb_encode(c), 1.0);
#elif VIEW == VIEW_NORMAL
    vec4 normal = texelFetch(u_normal, px, 0);  // w: the depth, 0 on the background
    out_color = vec4(normal.w > 0.0 ? normal.xyz * 0.5 + 0.5 : vec3(0.5), 1.0);
#elif VIEW == VIEW_ALBEDO
    vec4 albedo = texelFetch(u_albedo, px, 0);  // a: 0 on the background
    out_color = albedo.a > 0.0 ? vec4(srgb_encode(albedo.rgb), 1.0) : vec4(vec3(0.5), 1.0);
#else
    float d = texelFetch(u_depth, px, 0).DEPTH_CHANNEL;
    if (d <= 0.0) {
        out_color = vec4(vec3(0.5), 1.0);  // debug views: flat neutral grey (display value)
        return;
    }
#if VIEW == VIEW_AO || VIEW == VIEW_AO_RAW
    out_color = vec4(vec3(1.0 - occlusion(px)), 1.0);  // debug views are display values
#elif VIEW == VIEW_CURVATURE
    // Mean curvature H against the scene's radius R: 1/2 + tanh(H s R) / 2 (effects/colormaps.py).
    vec2 k = texelFetch(u_curvature, px, 0).rg;
    float t = 0.5 + 0.5 * tanh(0.5 * (k.x + k.y) * u_curvature_scale * u_clip.w);
    out_color = vec4(colormap(t), 1.0);
#elif VIEW == VIEW_DEPTH
    // 1 at the nearest point of the scene's bounding sphere, 0 at its farthest.
    float t = (d - u_depth_range.x) / max(u_depth_range.y - u_depth_range.x, 1e-9);
    out_color = vec4(colormap(1.0 - t), 1.0);
#elif VIEW == VIEW_BAKED
    out_color = vec4(vec3(texelFetch(u_surface, px, 0).a), 1.0);  // a display value, as ao
#elif VIEW == VIEW_EMISSIVE
    out_color = vec4(srgb_encode(texelFetch(u_surface, px, 0).rgb), 1.0);
#endif
#endif
}
