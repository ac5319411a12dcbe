// The geometric normal of a rasterised surface point, for the passes that draw the scene's
// triangles (gbuffer.frag, transparent.frag). The rule: the interpolated vertex normal, unit
// length; where its squared length is not above 1e-12 (zero normals in the file, or opposite
// vertex normals that cancel), the facet normal cross(dFdx(p), dFdy(p)) of the view position p
// the caller passes, whose screen-space derivatives along x and y span the triangle's plane.
// The result is unit length, or 0 where the facet normal is 0 too (never NaN). The facet
// normal is the vertex normal's side only on front faces: it always faces the eye (window x
// and y turn counter-clockwise seen from it); the caller then flips the normal of back faces.
// A 2x2 quad's derivatives come from one primitive, so they never cross a silhouette.
// Needs nothing.

vec3 geometric_normal(vec3 vertex_normal, vec3 p) {
    // Derivatives outside the branch: GLSL leaves them undefined in non-uniform control flow.
    vec3 facet = cross(dFdx(p), dFdy(p));
    vec3 n = vertex_normal;
    float len2 = dot(n, n);
    if (!(len2 > 1e-12)) {
        n = facet;
        len2 = dot(n, n);
    }
    return n * inversesqrt(max(len2, 1e-30));
}
