# The C++ example built against a fresh install: cmake --install into a prefix of its
# own, examples/cpp configured, built and run there, and what it wrote checked.
# With -DPYTHON (the interpreter) and -DPYTHON_DIR (the package's folder under the
# prefix), the installed Python package is imported and renders too.
#   cmake -DBUILD_DIR=... -DSOURCE_DIR=... -DWORK_DIR=... [-DPYTHON=... -DPYTHON_DIR=...] -P install_example.cmake
function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE status OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT status EQUAL 0)
    message(FATAL_ERROR "failed (${status}): ${ARGN}\n${out}\n${err}")
  endif()
  set(out "${out}" PARENT_SCOPE)
endfunction()

file(REMOVE_RECURSE ${WORK_DIR})
set(prefix ${WORK_DIR}/prefix)
run(${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${prefix})

# The installed headers stand alone: none of the renderer's own dependencies.
file(GLOB_RECURSE headers ${prefix}/include/*)
foreach(header ${headers})
  file(STRINGS ${header} private REGEX "#include [<\"](glm|simdjson|volk|gemmi|nlohmann|vulkan|CLI|stb|libdeflate|zlib)")
  if(private)
    message(FATAL_ERROR "${header} includes a private dependency: ${private}")
  endif()
endforeach()

run(${CMAKE_COMMAND} -S ${SOURCE_DIR}/examples/cpp -B ${WORK_DIR}/build -DCMAKE_BUILD_TYPE=Release
    -DCMAKE_PREFIX_PATH=${prefix} -DCMAKE_FIND_USE_PACKAGE_REGISTRY=OFF)
run(${CMAKE_COMMAND} --build ${WORK_DIR}/build)
run(${WORK_DIR}/build/helix ${WORK_DIR}/helix.png 3)
message(STATUS "${out}")
if(NOT out MATCHES "helix.png: 320x240, 120 cylinders, [1-9][0-9]?\\.[0-9]% of the pixels covered")
  message(FATAL_ERROR "unexpected output of helix: ${out}")
endif()

# A PNG of 320x240: the signature, then the IHDR chunk's width and height.
file(READ ${WORK_DIR}/helix.png head LIMIT 24 HEX)
if(NOT head STREQUAL "89504e470d0a1a0a0000000d4948445200000140000000f0")
  message(FATAL_ERROR "helix.png is not a 320x240 PNG: ${head}")
endif()

if(DEFINED PYTHON)
  # A file, as run() would split a -c program at its semicolons.
  file(WRITE ${WORK_DIR}/installed.py
       "import numpy as np\nimport cylcast\n"
       "scene = cylcast.Scene(np.zeros((1, 3)), np.ones((1, 3)), 0.5, width=8, height=6)\n"
       "print(cylcast.__file__, cylcast.render(scene, backend='cpu').shape)\n")
  run(${CMAKE_COMMAND} -E env PYTHONPATH=${prefix}/${PYTHON_DIR} ${PYTHON} ${WORK_DIR}/installed.py)
  if(NOT out MATCHES "^${prefix}/.*cylcast/__init__.py \\(6, 8, 3\\)")
    message(FATAL_ERROR "the installed Python package did not import from the prefix: ${out}")
  endif()
endif()
