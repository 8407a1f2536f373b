// Far-field intensity tables as files: IES LM-63 (2019 and 2002) and
// EULUMDAT (.ldt), written exactly as the formats say and read back with
// strict validation (docs/photometry.md says what is written and checked).
//
// Writers return the file's bytes (write them with nfp::WriteFileAtomic).
// Readers take the whole text and the name to report; every problem is an
// nfp::Error naming the file, the line and the field, and every declared
// count is checked against what the file can hold before anything is
// allocated for it.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "nfp/photometry/intensity.h"

namespace nfp::photometry {

// What the headers say about the luminaire beside its intensities.
struct LuminaireInfo {
  std::string test_report = "nfp export";       // IES [TEST]; EULUMDAT measurement report number
  std::string test_lab = "nearfield near-field photometry";  // [TESTLAB]; EULUMDAT company line
  std::string issue_date = "2000-01-01";        // [ISSUEDATE]; EULUMDAT date line
  std::string manufacturer = "unknown";         // [MANUFAC]
  std::string luminaire = "luminaire";          // [LUMINAIRE]; EULUMDAT luminaire name
  std::string file_name = "luminaire";          // EULUMDAT file name line
  // true: computed from simulated captures (LM-63-2019 file generation type
  // 1.00010, computer simulation); false: measured (1.00000, test at an
  // unaccredited laboratory: nearfield is not a laboratory).
  bool simulated = true;
  // The luminous opening, metres: along C0-C180 (length), along C90-C270
  // (width), and its height (0 for a flat opening).
  double length_m = 0.0;
  double width_m = 0.0;
  double height_m = 0.0;
  // The luminaire's flux, lm: EULUMDAT's lamp flux (absolute photometry:
  // intensities in cd per 1000 lm of it, light output ratio 100 %).
  double flux_lm = 0.0;
};

enum class IesVersion { k2002, k2019 };

// The IES file of `table` (any symmetry; its C planes become the horizontal
// angles, with C = 360 repeated for kNone; gamma the vertical angles):
// absolute photometry (1 lamp, lumens -1, multiplier 1), photometric type C,
// metres, TILT=NONE, CR LF line ends, lines of at most 80 characters.
std::string WriteIes(const IntensityTable& table, const LuminaireInfo& info, IesVersion version);

struct IesFile {
  IesVersion version = IesVersion::k2019;
  std::vector<std::pair<std::string, std::string>> keywords;  // in order; [MORE] joined with '\n'
  int lamps = 1;
  double lumens_per_lamp = -1.0;
  double multiplier = 1.0;
  int units = 2;            // 1 feet, 2 metres
  double width = 0.0, length = 0.0, height = 0.0;  // in `units`
  double ballast_factor = 1.0;
  double file_generation = 1.0;  // 2019: file-generation type; 2002: the "future use" field
  double input_watts = 0.0;
  // Candela values times multiplier and ballast factor; the symmetry from
  // the last horizontal angle (0 rotational, 90 quadrilateral, 180
  // bilateral, 360 none; the repeated C = 360 plane is dropped).
  IntensityTable table;
};
IesFile ParseIes(const std::string& text, const std::string& name);

// The EULUMDAT file of `table` (Isym 0, 1, 2 or 4 for none, rotational,
// bilateral, quadrilateral; the C90-C270-only symmetry, Isym 3, is never
// written): intensities in cd/klm of info.flux_lm, CR LF line ends.
std::string WriteEulumdat(const IntensityTable& table, const LuminaireInfo& info);

struct EulumdatFile {
  std::string company, report_number, luminaire_name, luminaire_number, file_name, date_user;
  int type_indicator = 0;  // Ityp
  int symmetry_indicator = 0;  // Isym
  double luminaire_length_mm = 0, luminaire_width_mm = 0, luminaire_height_mm = 0;
  double area_length_mm = 0, area_width_mm = 0;
  double downward_flux_fraction_percent = 0, light_output_ratio_percent = 0;
  double conversion_factor = 1, tilt_deg = 0;
  struct LampSet {
    int lamps = 0;
    std::string type;
    double flux_lm = 0;
    std::string colour, colour_rendering;
    double watts = 0;
  };
  std::vector<LampSet> lamp_sets;
  double direct_ratios[10] = {};
  // In candela: the file's cd/klm times the first lamp set's flux / 1000
  // times the conversion factor; the stored planes of Isym.
  IntensityTable table;
};
EulumdatFile ParseEulumdat(const std::string& text, const std::string& name);

}  // namespace nfp::photometry
