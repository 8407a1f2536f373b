# nfp::photometry: far-field intensity tables (IES LM-63, EULUMDAT), ray files
# (TM-25, Zemax binary source files) and near-field illuminance from .wlf
# light fields, and the simulator's truth for both (docs/photometry.md).
add_library(nfp_photometry
  eulumdat.cc
  export.cc
  illuminance.cc
  ies.cc
  intensity.cc
  rays.cc
  text_records.cc
  tm25.cc
  truth.cc
  zemax_source.cc)
add_library(nfp::photometry ALIAS nfp_photometry)
target_include_directories(nfp_photometry PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(nfp_photometry PUBLIC nfp::core nfp::codec nfp::acquisition PRIVATE Threads::Threads nfp_warnings)

nfp_add_test(photometry_test
  SOURCES export_test.cc illuminance_test.cc intensity_test.cc luminaire_files_test.cc ray_files_test.cc
          rays_test.cc tm25_test.cc truth_test.cc zemax_source_test.cc
  LIBS nfp::photometry nlohmann_json::nlohmann_json
  LABELS photometry)
if(TARGET photometry_test)
  target_compile_definitions(photometry_test PRIVATE NFP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    NFP_PHOTOMETRY_REGRESSIONS_DIR="${PROJECT_SOURCE_DIR}/fuzz/regressions_luminaire_files"
    NFP_TM25_REGRESSIONS_DIR="${PROJECT_SOURCE_DIR}/fuzz/regressions_tm25"
    NFP_TM25_CORPUS_DIR="${PROJECT_SOURCE_DIR}/fuzz/corpus_tm25"
    NFP_ZEMAX_REGRESSIONS_DIR="${PROJECT_SOURCE_DIR}/fuzz/regressions_zemax_source"
    NFP_ZEMAX_CORPUS_DIR="${PROJECT_SOURCE_DIR}/fuzz/corpus_zemax_source")
endif()
