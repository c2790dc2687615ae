// The procedural environment a refracted ray sees, so that bending is easy to see: a
// latitude–longitude checker of 15° cells in two greys, with the world's axes marked where
// the direction is within 10° of them: +x red, +y green, +z blue. `d` is a unit direction in
// world space. The NumPy oracle has the same function.
vec3 environment(vec3 d) {
    const float AXIS = 0.98480775;   // cos 10°
    if (d.x >= AXIS) return vec3(1.0, 0.1, 0.1);
    if (d.y >= AXIS) return vec3(0.1, 1.0, 0.1);
    if (d.z >= AXIS) return vec3(0.1, 0.1, 1.0);
    if (d.y <= -AXIS) return vec3(0.25);   // guard: the south pole, where atan(0, 0) is undefined
    const float CELL = 0.26179939;   // 15° in radians
    float latitude = asin(clamp(d.y, -1.0, 1.0));
    float longitude = atan(d.z, d.x);
    float parity = mod(floor(latitude / CELL) + floor(longitude / CELL), 2.0);
    return parity < 0.5 ? vec3(0.8) : vec3(0.25);
}
