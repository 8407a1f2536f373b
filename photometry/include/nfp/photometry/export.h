// `nfp export` as a library call: the far-field table of a luminaire's
// .wlf patches, its symmetry, and the IES and EULUMDAT files, with the flux
// checks that say how far the table is from the .wlf. The pipeline calls
// ExportLuminaire the same way the command does.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "nfp/codec/codec.h"
#include "nfp/photometry/intensity.h"
#include "nfp/photometry/luminaire_files.h"

namespace nfp::photometry {

struct ExportOptions {
  std::filesystem::path ies_path;  // empty: no IES file
  std::filesystem::path ldt_path;  // empty: no EULUMDAT file (neither: the summary alone)
  IesVersion ies_version = IesVersion::k2019;
  AngleGrid angles;
  PhotometricFrame frame;
  // "auto" (detect from the data) or a SymmetryName. A forced symmetry
  // averages the mirror images, whatever the data say.
  std::string symmetry = "auto";
  // Largest relative RMS mirror difference that counts as symmetric. 1 %:
  // below the resampling error of a measured field (docs/accuracy.md: 10 %
  // and more per cell, far less once averaged over the patch) and above the
  // direction grid's own asymmetry (0.3 % on the tests' fields).
  double symmetry_tolerance = 0.01;
  bool simulated = true;  // LM-63-2019 file generation type
  // Names; dimensions and flux are filled in, and an empty issue_date
  // becomes today's (UTC).
  LuminaireInfo info;
  // Throws nfp::Error naming the option (e.g. "--angles", "--symmetry").
  void Validate() const;
};

struct ExportSummary {
  IntensityTable table;  // as written (reduced to its symmetry)
  SymmetryReport symmetry;
  double wlf_flux_lm = 0.0;    // the .wlf files' own flux (from the coefficients)
  double table_flux_lm = 0.0;  // the written table's flux (TableFlux)
  // The table's flux at half the angle steps: |table - fine| estimates the
  // grid's quadrature error (an O(h^2) rule: the error is about 4/3 of it).
  double fine_table_flux_lm = 0.0;
  double max_candela = 0.0;
  std::vector<std::filesystem::path> written;
};

// Reads nothing, writes the requested files atomically (nothing is written
// if any check fails). `names` label errors (the .wlf paths).
ExportSummary ExportLuminaire(const std::vector<const codec::CompressedLightField*>& patches,
                              const std::vector<std::string>& names, const ExportOptions& options);

}  // namespace nfp::photometry
