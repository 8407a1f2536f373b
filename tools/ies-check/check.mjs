// Loads an IES file with two independent standard readers, three.js's
// IESLoader and Babylon.js's LoadIESData, and compares the intensity
// textures they build with the values nearfield expects (JSON written by
// photometry_test: both readers normalise by the peak candela).
// Usage: node check.mjs FILE.ies EXPECTED.json   (exit 0: both agree)
import { readFileSync } from 'node:fs';
import { IESLoader } from 'three/examples/jsm/loaders/IESLoader.js';
import { FloatType } from 'three';
import { LoadIESData } from '@babylonjs/core/Lights/IES/iesLoader.js';

const [iesPath, expectedPath] = process.argv.slice(2);
const text = readFileSync(iesPath, 'utf8');
const expected = JSON.parse(readFileSync(expectedPath, 'utf8'));

// Texture texel (phi = vertical index, theta = horizontal degree) is at
// data[phi + theta * 180] in both readers.
function compare(name, data, columns, want, tolerance) {
  let worst = 0;
  for (let theta = 0; theta < columns; ++theta)
    for (let phi = 0; phi < 180; ++phi) {
      const d = Math.abs(data[phi + theta * 180] - want[theta][phi]);
      if (!(d <= worst)) worst = d;  // NaN propagates
    }
  const ok = worst <= tolerance;
  console.log(`${name}: ${columns} x 180 texels, worst difference ${worst.toExponential(2)} of the peak (tolerance ${tolerance})`);
  return ok;
}

const loader = new IESLoader();
loader.type = FloatType;  // the default half float would round to 11 bits
const texture = loader.parse(text);
const threeColumns = texture.image.height;  // 1 for rotational tables, 360 otherwise
// Both readers interpolate bilinearly as nearfield does; the values differ
// only by float32 and the file's 7 significant digits.
const threeOk = compare('three.js IESLoader', texture.image.data, threeColumns, expected.three, 1e-5);
const babylon = LoadIESData(new TextEncoder().encode(text));
// Babylon.js fills a symmetric file's texels only over the stored C range
// (it writes each texel at its mirrored angle): compare those.
const babylonOk = compare('Babylon.js LoadIESData', babylon.data, expected.babylon.length, expected.babylon, 1e-5);
process.exit(threeOk && babylonOk ? 0 : 1);
