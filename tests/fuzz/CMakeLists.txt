# libFuzzer harnesses, one executable per <name>_fuzz.cpp (see README.md here).
# Configured only with -DSEAC_FUZZ=ON (scripts/fuzz does that in build-fuzz).

# The parts of seac::train the harnesses need, without the CLI subcommands
# (which pull in seac::render: OSMesa, libav, GLFW).
set(SEAC_FUZZ_TRAIN_SOURCES)
foreach(f IN ITEMS config crc32c evaluate metrics plot presets run_dir tensorboard threads trainer)
  list(APPEND SEAC_FUZZ_TRAIN_SOURCES ${PROJECT_SOURCE_DIR}/train/${f}.cpp)
endforeach()
add_library(seac_fuzz_train STATIC EXCLUDE_FROM_ALL ${SEAC_FUZZ_TRAIN_SOURCES})
target_include_directories(seac_fuzz_train PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(seac_fuzz_train PUBLIC seac::sim seac::agents PRIVATE seac_tb_proto)
target_compile_definitions(seac_fuzz_train PRIVATE SEAC_VERSION="${PROJECT_VERSION}")

add_custom_target(seac_fuzz)
# seac_add_fuzzer(<harness> <source> <library> [definitions...]): builds
# <build>/fuzz/<harness>_fuzz.
function(seac_add_fuzzer name source lib)
  add_executable(${name}_fuzz EXCLUDE_FROM_ALL ${source})
  target_link_libraries(${name}_fuzz PRIVATE ${lib} seac::warnings)
  target_compile_definitions(${name}_fuzz PRIVATE ${ARGN})
  target_link_options(${name}_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)
  set_target_properties(${name}_fuzz PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/fuzz)
  add_dependencies(seac_fuzz ${name}_fuzz)
endfunction()

# One state harness per world family.
seac_add_fuzzer(env_state_lbf env_state_fuzz.cpp seac::sim SEAC_FUZZ_FAMILY="lbf")
seac_add_fuzzer(env_state_rware env_state_fuzz.cpp seac::sim SEAC_FUZZ_FAMILY="rware")
seac_add_fuzzer(env_state_mj_rware env_state_fuzz.cpp seac::sim SEAC_FUZZ_FAMILY="mj-rware")
seac_add_fuzzer(env_state_mj_pp env_state_fuzz.cpp seac::sim SEAC_FUZZ_FAMILY="mj-predator-prey")
seac_add_fuzzer(env_state_mpe env_state_fuzz.cpp seac::sim SEAC_FUZZ_FAMILY="mpe-simple-tag")
seac_add_fuzzer(env_state_smaclite env_state_fuzz.cpp seac::sim SEAC_FUZZ_FAMILY="smaclite")
seac_add_fuzzer(conform conform_fuzz.cpp seac::sim)
seac_add_fuzzer(env_id env_id_fuzz.cpp seac::sim)
seac_add_fuzzer(learner_load learner_load_fuzz.cpp seac::agents)
seac_add_fuzzer(hyperparams hyperparams_fuzz.cpp seac_fuzz_train)
seac_add_fuzzer(train_config train_config_fuzz.cpp seac_fuzz_train)
seac_add_fuzzer(metrics_csv metrics_csv_fuzz.cpp seac_fuzz_train)
seac_add_fuzzer(run_dir run_dir_fuzz.cpp seac_fuzz_train)
seac_add_fuzzer(tensorboard tensorboard_fuzz.cpp seac_fuzz_train)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/checkpoint_fuzz.cpp)
  seac_add_fuzzer(checkpoint checkpoint_fuzz.cpp seac_fuzz_train)
endif()

# Writes the seed corpora (scripts/fuzz runs it).
add_executable(make_seeds EXCLUDE_FROM_ALL make_seeds.cpp)
target_link_libraries(make_seeds PRIVATE seac_fuzz_train seac::warnings)
target_link_options(make_seeds PRIVATE -fsanitize=address,undefined)
set_target_properties(make_seeds PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/fuzz)
add_dependencies(seac_fuzz make_seeds)
