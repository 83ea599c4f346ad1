# ITK is linked privately and included only by itk_bridge.cpp, so its headers cost compile time
# in this one file.
find_package(ITK REQUIRED COMPONENTS ITKCommon ITKIOImageBase ITKIONIFTI ITKIONRRD ITKIOMeta ITKIOGDCM)

add_library(medspring_image STATIC
  volume.cpp
  filters.cpp
  distance_transform.cpp
  mask_ops.cpp
  mask_metrics.cpp
  phantom.cpp
  slice_render.cpp
  volume_io.cpp
  itk_bridge.cpp
)
target_link_libraries(medspring_image PUBLIC medspring_core PRIVATE medspring_options ${ITK_LIBRARIES} ZLIB::ZLIB)
