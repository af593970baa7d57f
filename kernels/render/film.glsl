// The pixel's film record (src/image/film.h): the AOVs of sample 0 and the colour averaged
// over the samples (GpuPixel). A frame's samples may come in several dispatches
// (VulkanOptions::samplesPerDispatch): the first starts the pixel, each later one adds
// its samples' share of the colour and its counts to what the ones before wrote. A
// pixel whose ray is suspended (render.comp) keeps its record here and its sums in the
// ray-state buffer until it resumes.

// One dispatch's samples of one pixel.
struct PixelSamples {
  int index;          // the pixel's, row-major
  GpuPixel px;        // its record: started, or as the dispatches before wrote it
  vec3 color;         // the colour sum of this dispatch's samples
  float stepsInside;  // their primary steps that start inside an influence region
  float rejected;     // their primary rays' rejected step attempts
};

// The record of pixel k (row-major) in its chunk (gpu_scene.h, BR_CHUNKS), and writing it.
GpuPixel pixelAt(int k) {
  const int c = k >> tile.pixelChunkShift, i = k & ((1 << tile.pixelChunkShift) - 1);
  if (c == 0) return pixels0[i];
  if (c == 1) return pixels1[i];
  if (c == 2) return pixels2[i];
  return pixels3[i];
}

void setPixel(int k, GpuPixel px) {
  const int c = k >> tile.pixelChunkShift, i = k & ((1 << tile.pixelChunkShift) - 1);
  if (c == 0) pixels0[i] = px;
  else if (c == 1) pixels1[i] = px;
  else if (c == 2) pixels2[i] = px;
  else pixels3[i] = px;
}

// Whether invocation (i, j) of the tile is a pixel of the frame.
bool pixelInFrame(int i, int j) {
  if (int(gl_GlobalInvocationID.x) >= tile.tileWidth || int(gl_GlobalInvocationID.y) >= tile.tileHeight) return false;
  const int width = int(params.width), height = int(params.height);
  return i < width && j < height;
}

// Pixel (i, j) before this dispatch's samples.
PixelSamples openPixel(int i, int j) {
  PixelSamples f;
  f.index = j * int(params.width) + i;
  if (tile.sampleBegin == 0) {
    f.px.color = vec3(0.0);
    f.px.alpha = 0.0;
    f.px.escape = vec3(0.0);
    f.px.constraint = 0.0;
    f.px.fate = float(BR_FATE_NUMERICAL_FAILURE);
    f.px.id = -1.0;
    f.px.steps = 0.0;
    f.px.queries = 0.0;
    f.px.hit = vec3(0.0);
    f.px.redshift = 0.0;
    f.px.diskRadius = 0.0;
    f.px.pad0 = 0.0;
    f.px.pad1 = 0.0;
    f.px.stepsInside = 0.0;
    f.px.cycles = 0.0;
    f.px.queryCycles = 0.0;
    f.px.stepCycles = 0.0;
    f.px.rejected = 0.0;
  } else {
    f.px = pixelAt(f.index);
  }
  f.color = vec3(0.0);
  f.stepsInside = 0.0;
  f.rejected = 0.0;
  return f;
}

// The trace tr of sample s's camera ray (the AOVs, where s is sample 0; its counts).
void addTrace(inout PixelSamples f, int s, Trace tr) {
  f.px.steps += float(tr.steps);
  f.stepsInside += float(tr.stepsInside);
  f.rejected += float(tr.rejected);
  if (s == 0) {
    f.px.fate = float(tr.fate);
    f.px.id = tr.fate == BR_FATE_HIT ? float(tr.object) : -1.0;
    f.px.escape = tr.fate == BR_FATE_ESCAPED ? vec3(tr.escape) : vec3(0.0);
    f.px.constraint = float(tr.constraint);
    f.px.hit = tr.fate == BR_FATE_HIT ? vec3(tr.point) : vec3(0.0);
    f.px.redshift = float(tr.redshift);
    f.px.diskRadius = float(tr.diskRadius);
  }
}

// A sample's colour.
void addColor(inout PixelSamples f, vec3 color) { f.color += color; }

// The pixel as far as it got, written while its ray is suspended: the record with this
// dispatch's counters (the samples' sums go to the ray-state buffer: ray_state.glsl).
void suspendPixel(inout PixelSamples f) {
  addCounters(f.px);
  setPixel(f.index, f.px);
}

// The pixel written with this dispatch's samples and the invocation's counters.
void closePixel(inout PixelSamples f) {
  f.px.stepsInside += f.stepsInside;
  f.px.color += f.color / float(params.samples);
  f.px.alpha = 1.0;
  addCounters(f.px);
  f.px.rejected += f.rejected;
  setPixel(f.index, f.px);
}
