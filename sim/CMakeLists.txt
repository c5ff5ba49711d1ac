# seac::sim — environments only: no learning, no rendering.
file(GLOB SEAC_SIM_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/grid/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/physics/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/mpe/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/smaclite/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/adapter/*.cpp)
add_library(seac_sim STATIC ${SEAC_SIM_SOURCES})
add_library(seac::sim ALIAS seac_sim)
target_include_directories(seac_sim PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(seac_sim
  PUBLIC nlohmann_json::nlohmann_json
  PRIVATE mujoco::mujoco Eigen3::Eigen seac::warnings)
target_compile_definitions(seac_sim PRIVATE SEAC_MODELS_DIR="${SEAC_MODELS_DIR}")
# The MPE port computes in upstream's (numpy's) order of float64 operations:
# no fused multiply-adds, whatever -march a build uses.
file(GLOB SEAC_SIM_MPE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/mpe/*.cpp)
set_source_files_properties(${SEAC_SIM_MPE_SOURCES} PROPERTIES
  COMPILE_OPTIONS "$<$<CXX_COMPILER_ID:GNU,Clang>:-ffp-contract=off>")
# The SMAClite port computes in upstream's order of numpy operations, in
# numpy's float32 / float64 types: no fused multiply-adds either.
file(GLOB SEAC_SIM_SMACLITE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/smaclite/*.cpp)
set_source_files_properties(${SEAC_SIM_SMACLITE_SOURCES} PROPERTIES
  COMPILE_OPTIONS "$<$<CXX_COMPILER_ID:GNU,Clang>:-ffp-contract=off>")
