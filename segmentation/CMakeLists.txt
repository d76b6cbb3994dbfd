# gx::seg — XCT volume to sphere centres (ITK), QA images (OpenCV), synthetic scans.
file(GLOB GX_SEG_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/gx/seg/*.cpp)
if(GX_SEG_SOURCES)
  # Only the modules used (the full ITK_LIBRARIES drags in FFTW, not installed).
  find_package(ITK REQUIRED COMPONENTS ITKCommon ITKIOImageBase ITKIONRRD ITKIOMeta ITKSmoothing ITKDistanceMap)
  include(${ITK_USE_FILE})
  find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
  find_package(TIFF REQUIRED)
  add_library(gx_seg ${GX_SEG_SOURCES})
  add_library(gx::seg ALIAS gx_seg)
  target_include_directories(gx_seg PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} PRIVATE ${OpenCV_INCLUDE_DIRS})
  target_link_libraries(gx_seg PUBLIC gx::ana gx::io OpenMP::OpenMP_CXX ${ITK_LIBRARIES} ${OpenCV_LIBS} TIFF::TIFF)
endif()
