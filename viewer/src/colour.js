// A perceptually ordered colour scale (stops sampled from matplotlib's viridis), so that speed and
// dissipated energy read from dark (low) to yellow (high) in grey print as well.
const STOPS = [
  [0.267, 0.005, 0.329], [0.283, 0.141, 0.458], [0.254, 0.265, 0.53], [0.207, 0.372, 0.553],
  [0.164, 0.471, 0.558], [0.128, 0.567, 0.551], [0.135, 0.659, 0.518], [0.267, 0.749, 0.441],
  [0.478, 0.821, 0.318], [0.741, 0.873, 0.15], [0.993, 0.906, 0.144],
];

/** The colour of x in [0, 1] (clamped), written into the three.js Color `out`. */
export function colormap(x, out) {
  const u = Math.min(Math.max(Number.isFinite(x) ? x : 0, 0), 1) * (STOPS.length - 1);
  const i = Math.min(Math.floor(u), STOPS.length - 2);
  const a = u - i;
  const [p, q] = [STOPS[i], STOPS[i + 1]];
  return out.setRGB(p[0] + a * (q[0] - p[0]), p[1] + a * (q[1] - p[1]), p[2] + a * (q[2] - p[2]));
}

/** A CSS gradient of the scale, for the legend. */
export function cssGradient() {
  const c = STOPS.map((s, i) => `rgb(${s.map((x) => Math.round(255 * x)).join(',')}) ${(100 * i) / (STOPS.length - 1)}%`);
  return `linear-gradient(to right, ${c.join(', ')})`;
}
