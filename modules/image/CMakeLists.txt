# ITK stays inside this module: linked PRIVATE, included only by src/itk_io.cpp and src/filters.cpp.
find_package(ITK 5.2 REQUIRED COMPONENTS ITKIOGDCM ITKIONRRD ITKIONIFTI ITKIOMeta ITKSmoothing
             ITKImageGrid ITKConnectedComponents ITKCommon)
# GDCM directly for scanning DICOM folders by tag without decoding pixels.
find_package(GDCM REQUIRED)
find_package(ZLIB REQUIRED)

volmesh_module(image
  SOURCES src/volume.cpp src/io.cpp src/inr.cpp src/seg_nrrd.cpp src/summary.cpp src/itk_io.cpp src/dicom_file.cpp src/dicom_geometry.cpp src/child_process.cpp src/filters.cpp
  DEPS volmesh::core
  PRIVATE_DEPS ${ITK_LIBRARIES} gdcmMSFF ZLIB::ZLIB)
target_include_directories(volmesh_image SYSTEM PRIVATE ${ITK_INCLUDE_DIRS} ${GDCM_INCLUDE_DIRS})
if(CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  # Debian's ITK 5.2 was configured with gcc: its generated itk_compiler_detection.h stops with "Unsupported
  # compiler" for any other. Clang speaks the GNU dialect those headers test for, so the two files that
  # include ITK tell them they are gcc 5 (new enough for ITK's feature tests, old enough that glibc's
  # headers use no attribute clang lacks); only the clang fuzz build (pipelines/fuzz) needs this.
  set_source_files_properties(src/itk_io.cpp src/filters.cpp PROPERTIES
                              COMPILE_OPTIONS "-U__clang__;-D__GNUC__=5;-D__GNUC_MINOR__=0;-Wno-builtin-macro-redefined")
endif()

if(VOLMESH_TESTS)
  # GDCM directly too: the DICOM tests damage the tags of series they wrote.
  volmesh_test(image_tests SOURCES tests/image_tests.cpp tests/seg_nrrd_tests.cpp DEPS volmesh::image gdcmMSFF ZLIB::ZLIB)
  target_include_directories(image_tests SYSTEM PRIVATE ${GDCM_INCLUDE_DIRS})
endif()
