# seac::agents — learners (networks, storage, losses, optimisation); no env code.
file(GLOB SEAC_AGENTS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(seac_agents STATIC ${SEAC_AGENTS_SOURCES})
add_library(seac::agents ALIAS seac_agents)
target_include_directories(seac_agents PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(seac_agents
  PUBLIC ${TORCH_LIBRARIES} nlohmann_json::nlohmann_json
  PRIVATE Eigen3::Eigen seac::warnings)
# The fast backend calls cblas_sgemm; Debian's libblas.so.3 is OpenBLAS when
# libopenblas0-openmp is installed (the reference BLAS otherwise).
find_package(BLAS REQUIRED)
target_link_libraries(seac_agents PRIVATE ${BLAS_LIBRARIES})
# Lets the fast backends' Adam loop vectorise sqrt (errno is never read).
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/kernels.cpp ${CMAKE_CURRENT_SOURCE_DIR}/fast_backend.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/q_fast_backend.cpp PROPERTIES COMPILE_OPTIONS -fno-math-errno)
