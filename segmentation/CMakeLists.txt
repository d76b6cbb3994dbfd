# gx::seg — XCT volume to sphere centres (ITK), QA images (OpenCV), synthetic scans.
set(GX_SEG_SOURCES
  gx/seg/filters.cpp
  gx/seg/itk_filters.cpp
  gx/seg/qa_images.cpp
  gx/seg/seg_pipeline.cpp
  gx/seg/slabs.cpp
  gx/seg/subvoxel_fit.cpp
  gx/seg/synth_render.cpp
  gx/seg/synthetic_packing.cpp
  gx/seg/volume_io.cpp)
# Only the modules used (the full ITK_LIBRARIES drags in FFTW, not installed).
find_package(ITK REQUIRED COMPONENTS ITKCommon ITKIOImageBase ITKIONRRD ITKIOMeta ITKSmoothing ITKDistanceMap)
include(${ITK_USE_FILE})
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(TIFF REQUIRED)
add_library(gx_seg ${GX_SEG_SOURCES})
add_library(gx::seg ALIAS gx_seg)
target_include_directories(gx_seg PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(gx_seg PUBLIC gx::ana gx::io OpenMP::OpenMP_CXX ${ITK_LIBRARIES} ${OpenCV_LIBS} TIFF::TIFF)
