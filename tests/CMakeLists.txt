# One test executable per source folder; files mirror the source tree.
add_library(seac_catch_main OBJECT catch_main.cpp)
target_link_libraries(seac_catch_main PUBLIC Catch2::Catch2)

set(SEAC_TEST_DATA "${CMAKE_CURRENT_SOURCE_DIR}/data")

function(seac_add_test_suite name)
  cmake_parse_arguments(ARG "" "" "DIRS;LIBS" ${ARGN})
  set(sources)
  foreach(dir IN LISTS ARG_DIRS)
    file(GLOB dir_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/*.cpp)
    list(APPEND sources ${dir_sources})
  endforeach()
  if(NOT sources)
    return()
  endif()
  add_executable(${name} ${sources} $<TARGET_OBJECTS:seac_catch_main>)
  target_link_libraries(${name} PRIVATE Catch2::Catch2 ${ARG_LIBS} seac::warnings)
  target_compile_definitions(${name} PRIVATE
    SEAC_TEST_DATA="${SEAC_TEST_DATA}" SEAC_BINARY="$<TARGET_FILE:seac>"
    SEAC_MODELS_DIR="${SEAC_MODELS_DIR}")
  catch_discover_tests(${name} TEST_PREFIX "${name}:" PROPERTIES TIMEOUT 600)
endfunction()

seac_add_test_suite(sim_tests DIRS sim sim/grid sim/physics sim/adapter sim/mpe sim/smaclite LIBS seac::sim mujoco::mujoco)
seac_add_test_suite(agents_tests DIRS agents LIBS seac::agents)
seac_add_test_suite(render_tests DIRS render LIBS seac::render seac::sim mujoco::mujoco)
seac_add_test_suite(train_tests DIRS train LIBS seac::train)
# The train tests run the built binary (SEAC_BINARY).
if(TARGET train_tests)
  add_dependencies(train_tests seac)
endif()
# So do the render tests (seac render / view / bench render).
if(TARGET render_tests)
  add_dependencies(render_tests seac)
endif()
# The Python module's tests (pytest, tests/python), against this build's module.
if(TARGET seac_python)
  add_test(NAME python_tests
           COMMAND ${SEAC_PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python)
  set_tests_properties(python_tests PROPERTIES TIMEOUT 600
                       ENVIRONMENT "PYTHONPATH=${SEAC_PYTHON_DIR}")
endif()
# seac reproduce --backend slurm against a single-node Slurm the script starts itself.
if(TARGET seac)
  add_test(NAME train_slurm COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/train/slurm_test.sh $<TARGET_FILE:seac>)
  set_tests_properties(train_slurm PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77)
endif()
