// Occlusion of the quadric z = ½(k_max x² + k_min y²) within a radius, in closed form per
// azimuth (Hattori, Kubo, Morishima, GRAPP 2012; derivation and accuracy in
// docs/curvature-ao.md; numpy twin in engine/quadric_ao.py). Shared by curvature_ao.frag and
// curvature_ao_fused.frag.
// Input of quadric_occlusion(): x = radius x curvature_scale x (k_max, k_min) (dimensionless).
// Output: cosine-weighted occlusion A in [0, 1], 0 = open.
// Defines: MODE (0 = exact, 1 = paper), QUADRATURE (nodes of the exact mode), SURFACE (0 =
// parabola: the paper's quadric, horizon c*(x); 1 = circle of curvature: sin h = min(x / 2, 1)).
// Uniform u_nodes[i] = (s_i, sqrt(s_i) / QUADRATURE): Gauss–Chebyshev nodes on [0, 1].

#define MODE_EXACT 0
#define MODE_PAPER 1
#ifndef SURFACE
#define SURFACE 0
#endif

uniform vec2 u_nodes[QUADRATURE];

// With a = sqrt(1 + x²) the horizon is c*(x) = (a - 1) / x = x / (a + 1), and
// c*² = (a - 1)² / (a² - 1) = (a - 1) / (a + 1): one square root and one division, none by x.
float horizon_squared(float x) {
#if SURFACE == 1
    float sh = min(0.5 * x, 1.0);  // circle of curvature x / r: chord 2 sin h / κ = r
    return sh * sh;
#else
    float a = sqrt(1.0 + x * x);
    return (a - 1.0) / (a + 1.0);
#endif
}

float quadric_occlusion(vec2 x) {
#if MODE == MODE_PAPER
    // One horizon for every azimuth, from the mean normal curvature (k_max + k_min) / 2.
    return horizon_squared(max(0.5 * (x.x + x.y), 0.0));
#else
    // A = (1/2π) ∫ c*(x(φ))² dφ with x(φ) = x_max cos²φ + x_min sin²φ. In t = cos²φ this is
    // (1/π) ∫ c*(x_min + (x_max - x_min) t)² dt / sqrt(t(1 - t)); only t in [t0, 1] occludes
    // (x >= 0), and t = t0 + (1 - t0) s maps that arc onto the Chebyshev nodes s_i:
    // A = sqrt(1 - t0) Σ c*(x(t_i))² sqrt(s_i / t_i) / n, each term (a - 1) / ((a + 1) sqrt(t_i))
    // (two square roots and one division: on llvmpipe inversesqrt is no cheaper than that).
    float span = x.x - x.y;
    float t0 = clamp(-x.y / max(span, 1e-30), 0.0, 1.0);  // 0 concave, 1 convex
    float arc = 1.0 - t0;
    float sum = 0.0;
    for (int i = 0; i < QUADRATURE; ++i) {
        float t = t0 + arc * u_nodes[i].x;
        float xi = x.y + span * t;
#if SURFACE == 1
        float sh = min(0.5 * xi, 1.0);
        sum += u_nodes[i].y * sh * sh / sqrt(t);
#else
        float a = sqrt(1.0 + xi * xi);
        sum += u_nodes[i].y * (a - 1.0) / ((a + 1.0) * sqrt(t));
#endif
    }
    return sqrt(arc) * sum;
#endif
}
