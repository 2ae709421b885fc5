// The page's controls (play/pause, time slider, playback rate, colour quantity) and legend, built
// here so that the Rust side only embeds data and this script.
import { cssGradient } from './colour.js';

const CSS = `
body { margin: 0; overflow: hidden; font: 13px sans-serif; color: #222; }
#panel { position: absolute; top: 10px; left: 10px; background: rgba(255,255,255,0.88);
  padding: 8px 10px; border-radius: 6px; max-width: 440px; box-shadow: 0 1px 4px rgba(0,0,0,0.2); }
#panel h1 { font-size: 15px; margin: 0 0 4px; }
#panel .row { display: flex; align-items: center; gap: 8px; margin: 5px 0; }
#slider { flex: 1; min-width: 220px; }
#time { font-variant-numeric: tabular-nums; min-width: 6.5em; }
#legend { height: 10px; border: 1px solid #888; margin-top: 3px; }
#legend-labels { display: flex; justify-content: space-between; font-size: 11px; }
#note { font-size: 11px; color: #555; margin-top: 4px; }
`;

const SLIDER_STEPS = 1000;

/** Builds the controls for `run`; `on.onTime(t)` when the slider moves, `on.onColour()` when the
 * colour quantity changes. Returns what the renderer asks of them. */
export function buildUi(run, on) {
  const style = document.createElement('style');
  style.textContent = CSS;
  document.head.appendChild(style);
  const t0 = run.times[0];
  const t1 = run.times[run.times.length - 1];
  const hasDiss = !!run.dissipation;
  const panel = document.createElement('div');
  panel.id = 'panel';
  panel.innerHTML = `
    <h1></h1>
    <div><span id="count"></span>, <span id="frames"></span></div>
    <div class="row"><button id="play">Play</button>
      <input id="slider" type="range" min="0" max="${SLIDER_STEPS}" step="1" value="0">
      <span id="time"></span></div>
    <div class="row">Colour <select id="colour"><option value="speed">speed</option>
      <option value="dissipation"${hasDiss ? '' : ' disabled'}>dissipated energy</option></select>
      Rate <select id="rate"><option value="0.1">0.1x</option><option value="0.25">0.25x</option>
      <option value="0.5" selected>0.5x</option><option value="1">1x</option><option value="2">2x</option></select></div>
    <div id="legend"></div><div id="legend-labels"><span id="lo"></span><span id="unit"></span><span id="hi"></span></div>
    <div id="note"></div>`;
  document.body.appendChild(panel);
  const $ = (id) => document.getElementById(id);
  $('legend').style.background = cssGradient();
  panel.querySelector('h1').textContent = run.name;
  $('count').textContent = `${run.ids.length} bricks`;
  $('frames').textContent = `${run.times.length} frames from ${t0.toFixed(2)} to ${t1.toFixed(2)} s`;
  $('note').textContent = [
    hasDiss
      ? `Dissipated energy: cumulated per brick since the start (${run.dissipation.source}), log scale.`
      : 'Speed only: this run has no per-brick dissipation (add the body-dissipation observer).',
    'Between frames the page interpolates. Drag to orbit, scroll to zoom, right-drag to pan.',
  ].join(' ');

  const slider = $('slider');
  const toTime = (v) => t0 + ((t1 - t0) * v) / SLIDER_STEPS;
  let playing = false;
  const play = $('play');
  play.onclick = () => {
    playing = !playing;
    play.textContent = playing ? 'Pause' : 'Play';
  };
  slider.addEventListener('input', () => on.onTime(toTime(Number(slider.value))));
  const legend = () => {
    const d = $('colour').value === 'dissipation';
    $('lo').textContent = d ? run.dissipation.low.toExponential(1) : '0';
    $('hi').textContent = d ? run.dissipation.max.toExponential(1) : run.speed.range.toFixed(2);
    $('unit').textContent = d ? 'J (per brick)' : 'speed, m/s';
  };
  $('colour').addEventListener('change', () => { legend(); on.onColour(); });
  legend();

  const lowLog = hasDiss ? Math.log10(run.dissipation.low) : 0;
  const highLog = hasDiss ? Math.log10(run.dissipation.max) : 1;
  return {
    playing: () => playing,
    rate: () => Number($('rate').value),
    colourMode: () => $('colour').value,
    showTime: (t) => ($('time').textContent = `t = ${t.toFixed(3)} s`),
    setSlider: (t) => (slider.value = String(Math.round(((t - t0) / Math.max(t1 - t0, 1e-12)) * SLIDER_STEPS))),
    // Colour coordinates in [0, 1]: speed linear up to the run's range, energy on a log scale.
    scale: {
      speed: (v) => v / run.speed.range,
      dissipation: (e) => (e > 0 ? (Math.log10(e) - lowLog) / (highLog - lowLog) : 0),
    },
  };
}
