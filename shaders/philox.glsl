// Philox4x32-10 (Salmon et al., "Parallel random numbers: as easy as 1, 2, 3", SC 2011): a
// counter-based generator, so element i's numbers depend only on (seed, stream, i), on every
// device, in any dispatch order. Integer arithmetic only: the bits are identical everywhere.
uvec4 philox4x32(uvec4 ctr, uvec2 key) {
  const uint M0 = 0xD2511F53u, M1 = 0xCD9E8D57u, W0 = 0x9E3779B9u, W1 = 0xBB67AE85u;
  for (int r = 0; r < 10; ++r) {
    uint hi0, lo0, hi1, lo1;
    umulExtended(M0, ctr.x, hi0, lo0);
    umulExtended(M1, ctr.z, hi1, lo1);
    ctr = uvec4(hi1 ^ ctr.y ^ key.x, lo1, hi0 ^ ctr.w ^ key.y, lo0);
    key += uvec2(W0, W1);
  }
  return ctr;
}
// A uniform float in (0, 1]: 24 random bits, never 0 (safe for log).
float u01(uint bits) { return (float(bits >> 8) + 1.0) * (1.0 / 16777216.0); }
