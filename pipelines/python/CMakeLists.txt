# The Python module `volmesh`: the package's Python files and its native part _volmesh (pybind11), put
# together in build/python/volmesh, so that after a build `PYTHONPATH=build/python python3 -c "import
# volmesh"` works. Built for Debian's /usr/bin/python3, whose numpy, nibabel and meshio the tests use.
set(PYBIND11_FINDPYTHON ON)
set(Python_EXECUTABLE /usr/bin/python3)
find_package(Python 3 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG REQUIRED)

# No link-time optimisation (pybind11 adds it unless this is set): linking the whole pipeline into the
# module with it takes minutes on 2 cores, for nothing measurable (the time is in the library).
set(CMAKE_INTERPROCEDURAL_OPTIMIZATION OFF)
set(VOLMESH_PYTHON_DIR ${CMAKE_BINARY_DIR}/python)
pybind11_add_module(_volmesh MODULE volmesh_python.cpp)
target_link_libraries(_volmesh PRIVATE volmesh::pipeline volmesh::core)
target_compile_options(_volmesh PRIVATE -Wall -Wextra)
set_target_properties(_volmesh PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${VOLMESH_PYTHON_DIR}/volmesh)
# The package's Python files beside it (copied again whenever they change).
configure_file(volmesh/__init__.py ${VOLMESH_PYTHON_DIR}/volmesh/__init__.py COPYONLY)

# `cmake --install`: into the Debian python3's path for the install prefix (/usr/local:
# /usr/local/lib/python3.11/dist-packages, which Debian's python3 searches).
set(VOLMESH_PYTHON_INSTALL_DIR lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/dist-packages/volmesh
    CACHE STRING "Where `cmake --install` puts the volmesh Python package, under the install prefix")
install(TARGETS _volmesh LIBRARY DESTINATION ${VOLMESH_PYTHON_INSTALL_DIR})
install(FILES volmesh/__init__.py DESTINATION ${VOLMESH_PYTHON_INSTALL_DIR})

if(VOLMESH_TESTS)
  # pytest from Debian (python3-pytest), one ctest test per file (they run side by side), with the built
  # package first on the path; -p no:cacheprovider: no .pytest_cache in the source tree.
  foreach(suite mesh front segmentation)
    add_test(NAME python.${suite}
             COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_${suite}.py
                     --volmesh=$<TARGET_FILE:volmesh> --testdata=${VOLMESH_TESTDATA_DIR} --basetemp=${CMAKE_CURRENT_BINARY_DIR}/pytest_${suite})
  endforeach()
  add_test(NAME python.examples
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/run_examples.sh $<TARGET_FILE:volmesh> ${Python_EXECUTABLE} ${VOLMESH_TESTDATA_DIR}
                   ${CMAKE_CURRENT_SOURCE_DIR}/examples)
  set_tests_properties(python.mesh python.front python.segmentation python.examples PROPERTIES ENVIRONMENT "PYTHONPATH=${VOLMESH_PYTHON_DIR};PYTHONDONTWRITEBYTECODE=1;MPLBACKEND=Agg")
endif()
