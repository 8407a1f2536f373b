# Scenes, the ray tracer and the true light field (issue 3, items 1-4).
target_sources(nfp_acquisition PRIVATE
  ${CMAKE_CURRENT_LIST_DIR}/scene.cc
  ${CMAKE_CURRENT_LIST_DIR}/tracer.cc
  ${CMAKE_CURRENT_LIST_DIR}/light_field.cc)
nfp_add_test(acquisition_scene_test
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/scene_test.cc ${CMAKE_CURRENT_LIST_DIR}/tracer_test.cc
  LIBS nfp::acquisition
  LABELS acquisition)
if(TARGET acquisition_scene_test)
  target_compile_definitions(acquisition_scene_test PRIVATE
    NFP_SCENES_DIR="${PROJECT_SOURCE_DIR}/configs/scenes")
endif()
