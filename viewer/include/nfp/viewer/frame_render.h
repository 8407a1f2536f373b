// A frame of the viewer, from the files' levels to the 8-bit codes the page
// shows: the part of the server's work that the page's WebAssembly renderer
// (viewer/wasm/) compiles from the same sources, so that both draw the same
// pixels. Needs the codec, render::RenderView and Eigen only.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <string>

#include "nfp/render/render.h"
#include "nfp/viewer/catalog.h"
#include "nfp/viewer/request.h"

namespace nfp::viewer {

// Renders every field together (render::RenderView, as `nfp render` with
// several inputs), each cut to request.level (clamped to the field's own
// depth; -1: full), from the level's decode where the field has one
// (LoadedField::decoded), else by walking its tree. The fields must have one
// channel count (else nfp::Error).
render::View RenderFrame(std::span<const std::shared_ptr<const LoadedField>> fields, const FrameRequest& request,
                         int threads);

// 256 RGB triples: a false-colour map (the viewer's is OpenCV's inferno, InfernoTable in frames.h).
using ColourTable = std::array<std::array<uint8_t, 3>, 256>;

// A view as the 8-bit codes the page shows, at `exposure` (> 0): kSrgb is
// render::ToneMap (one byte a pixel for 1 or 2 channels, which it shows grey;
// RGB for 3 or 4), kFalseColour the `false_colour` entry of
// round(255 * clamp(DisplayLuminance * exposure, 0, 1)), black where the view
// saw no patch (3 bytes a pixel). Rows top to bottom.
std::string CodeBytes(const render::View& view, FrameRequest::Codes codes, double exposure,
                      const ColourTable& false_colour);
// Bytes a pixel of CodeBytes.
int CodeBytesPerPixel(const render::View& view, FrameRequest::Codes codes);

}  // namespace nfp::viewer
