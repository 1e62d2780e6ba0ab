# ITK stays inside this module: linked PRIVATE, included only by src/itk_io.cpp and src/filters.cpp.
find_package(ITK 5.2 REQUIRED COMPONENTS ITKIOGDCM ITKIONRRD ITKIONIFTI ITKIOMeta ITKSmoothing
             ITKImageGrid ITKConnectedComponents ITKCommon)
# GDCM directly for scanning DICOM folders by tag without decoding pixels.
find_package(GDCM REQUIRED)
find_package(ZLIB REQUIRED)

volmesh_module(image
  SOURCES src/volume.cpp src/io.cpp src/inr.cpp src/summary.cpp src/itk_io.cpp src/filters.cpp
  DEPS volmesh::core
  PRIVATE_DEPS ${ITK_LIBRARIES} gdcmMSFF ZLIB::ZLIB)
target_include_directories(volmesh_image SYSTEM PRIVATE ${ITK_INCLUDE_DIRS} ${GDCM_INCLUDE_DIRS})

if(VOLMESH_TESTS)
  volmesh_test(image_tests SOURCES tests/image_tests.cpp DEPS volmesh::image ZLIB::ZLIB)
endif()
