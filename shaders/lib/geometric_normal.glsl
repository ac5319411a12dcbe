// The geometric normal of a rasterised surface point, for the passes that draw the scene's
// triangles (gbuffer.frag, transparent.frag), on the front side of the triangle (the side its
// winding and its vertex normals point to: engine/scene/mesh_arrays.py wind_along_normals); the
// caller flips it on back faces (two-sided surfaces, as glTF's doubleSided).
// The rule: the interpolated vertex normal; where its squared length is not above 1e-12 (zero
// normals in the file, or opposite face normals cancelling at a shared vertex) the facet normal
// cross(dFdx(p), dFdy(p)) of the view position p the caller passes. That cross product faces
// the eye whatever the winding (dFdx and dFdy step right and up on the screen), so on a back
// face it is negated to the front side. Unit length, or 0 where the facet normal is 0 too
// (never NaN). A 2x2 quad's derivatives come from one primitive: they never cross a silhouette.
// Needs nothing.

vec3 geometric_normal(vec3 vertex_normal, vec3 p) {
    // Derivatives outside the branch: GLSL leaves them undefined in non-uniform control flow.
    vec3 facet = cross(dFdx(p), dFdy(p));
    vec3 n = vertex_normal;
    float len2 = dot(n, n);
    if (!(len2 > 1e-12)) {
        n = gl_FrontFacing ? facet : -facet;
        len2 = dot(n, n);
    }
    return n * inversesqrt(max(len2, 1e-30));
}
