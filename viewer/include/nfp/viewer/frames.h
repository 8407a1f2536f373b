// What the viewer's server computes for the page: views at a level of
// detail, picks, slices, and their bytes on the wire.
//
// Wire format of an image (a view or a slice): width * height * channels
// little-endian float32 values (radiance in the file's units, channels
// interleaved, rows top to bottom), then for a view width * height bytes of
// coverage (round(255 * coverage)). Sizes and timings travel in headers.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>

#include "nfp/codec/slice.h"
#include "nfp/photometry/illuminance.h"
#include "nfp/photometry/intensity.h"
#include "nfp/render/render.h"
#include "nfp/viewer/catalog.h"
#include "nfp/viewer/frame_render.h"
#include "nfp/viewer/request.h"

namespace nfp::viewer {

struct Pick {
  size_t field = 0;                     // index into the fields given
  std::array<double, 4> q = {0, 0, 0, 0};  // (u, v, kappa, lambda) of the nearest front hit
};
// The nearest patch front the pixel's centre ray meets, if any.
std::optional<Pick> PickPatch(std::span<const std::shared_ptr<const LoadedField>> fields, const PickRequest& request);

// The angular (positional) or spatial (directional) slice of one field at a
// level (-1: full; else clamped to the field's depth), codec::SliceFilter::kMipmap.
codec::Image AngularSlice(const LoadedField& field, const SliceRequest& request);
codec::Image SpatialSlice(const LoadedField& field, const SliceRequest& request);

// The far-field intensity of the luminaire made of `fields` (all together,
// as `nfp export` takes them): photometry::FarFieldTable on nfp export's
// default angle steps (5 degree C planes, 2.5 degree gamma) and photometric
// frame (nadir -z, C0 +x), every C plane (no symmetry). Throws nfp::Error
// (naming the file) for a field not in cd/m^2 or not 1 or 3 channels.
photometry::IntensityTable FarField(std::span<const std::shared_ptr<const LoadedField>> fields,
                                    std::span<const std::string> names);

// The near-field illuminance of every field together, as `nfp illuminance`
// computes it (its angular images are made here, once per set of files).
// Throws as FarField.
std::shared_ptr<const photometry::NearFieldIlluminance> NearField(
    std::span<const std::shared_ptr<const LoadedField>> fields, std::span<const std::string> names, int threads);

// lx per receiver of `plane`, row-major with j (along v) outer.
std::vector<double> Illuminance(const photometry::NearFieldIlluminance& near_field,
                                const photometry::ReceiverPlane& plane);

std::string ViewBytes(const render::View& view);

// OpenCV's COLORMAP_INFERNO as 256 RGB triples, the table `nfp render` uses.
const ColourTable& InfernoTable();

// CodeBytes (frame_render.h) with InfernoTable() as the false colours.
std::string CodeBytes(const render::View& view, FrameRequest::Codes codes, double exposure);
std::string ImageBytes(const codec::Image& image);

}  // namespace nfp::viewer
