// The contrast of an occlusion value, one law for the estimators (lib/ao_estimator.glsl's
// callers: their `power` parameter) and the composite (its `ao_power`, what the image shows).
// Needs nothing.

// The occlusion A = 1 - V^power of a visibility V in [0, 1] (gl_ssao's intensity: power 1
// keeps V, more darkens; the composite passes V = 1 - A of an estimator's result).
float ao_with_power(float visibility, float power) {
    return 1.0 - pow(visibility, power);
}
