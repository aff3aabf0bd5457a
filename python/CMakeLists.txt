# The Python module: python/cylcast/ (the package) around _cylcast (bindings.cpp),
# laid out in the build tree as it is installed, so that PYTHONPATH=build/python works.
#
# The system's interpreter, whatever comes first on PATH (a pyenv or a virtual
# environment may lack numpy): Debian's python3-numpy and pybind11-dev are for it.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The Python interpreter the module is built for")
endif()
find_package(Python3 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
execute_process(COMMAND ${Python3_EXECUTABLE} -c "import numpy" RESULT_VARIABLE numpy_missing OUTPUT_QUIET ERROR_QUIET)
if(numpy_missing)
  message(FATAL_ERROR "CYLCAST_PYTHON: ${Python3_EXECUTABLE} cannot import numpy (Debian: python3-numpy), "
                      "or pass -DPython3_EXECUTABLE=...")
endif()
find_package(pybind11 2.6 CONFIG REQUIRED)

set(package_dir ${CMAKE_BINARY_DIR}/python/cylcast)
# NO_EXTRAS: no link-time optimisation, which would compile again at link time under
# flags of its own choosing; -ffp-contract=off holds as for every other file.
pybind11_add_module(_cylcast MODULE NO_EXTRAS bindings.cpp)
target_link_libraries(_cylcast PRIVATE cylcast_api)
set_target_properties(_cylcast PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${package_dir})
configure_file(cylcast/__init__.py ${package_dir}/__init__.py COPYONLY)

# Where this interpreter looks for packages, relative to the install prefix (Debian's
# python3: lib/python3.11/dist-packages under /usr/local), so that --prefix moves it.
execute_process(
  COMMAND ${Python3_EXECUTABLE} -c
          "import sysconfig; print(sysconfig.get_path('platlib', vars={'platbase': '@', 'base': '@'}).split('@/', 1)[1])"
  OUTPUT_VARIABLE platlib OUTPUT_STRIP_TRAILING_WHITESPACE COMMAND_ERROR_IS_FATAL ANY)
string(REGEX REPLACE "^local/" "" platlib "${platlib}")
set(CYLCAST_PYTHON_INSTALL_DIR ${platlib} CACHE PATH "Where cmake --install puts the cylcast package, under the prefix")
install(TARGETS _cylcast LIBRARY DESTINATION ${CYLCAST_PYTHON_INSTALL_DIR}/cylcast)
install(FILES cylcast/__init__.py DESTINATION ${CYLCAST_PYTHON_INSTALL_DIR}/cylcast)
