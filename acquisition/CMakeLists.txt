# nfp::acquisition: the simulated gantry rig. While its parts are built in
# parallel, each lists its sources and tests in a .cmake file of its own
# (camera.cmake, scene.cmake, rig.cmake); they are folded into this file once
# all have landed.
set(nfp_acquisition_parts "")
foreach(part camera scene rig)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}.cmake)
    list(APPEND nfp_acquisition_parts ${part})
  endif()
endforeach()
if(nfp_acquisition_parts)
  add_library(nfp_acquisition)
  add_library(nfp::acquisition ALIAS nfp_acquisition)
  target_include_directories(nfp_acquisition PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(nfp_acquisition
    PUBLIC nfp::core nfp::io
    PRIVATE Threads::Threads nfp_warnings)
  foreach(part ${nfp_acquisition_parts})
    include(${CMAKE_CURRENT_SOURCE_DIR}/${part}.cmake)
  endforeach()
endif()
