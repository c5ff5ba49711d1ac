// Which BLAS the fast backend's sgemm calls run on, for benchmark output.
#pragma once

#include <string>

namespace seac::agents {

// "<openblas_get_config()>, core <name>" when OpenBLAS is loaded, else
// "BLAS (not OpenBLAS)". OpenBLAS chooses its kernels when it loads, from
// the CPU or from OPENBLAS_CORETYPE: this project's development machines set
// OPENBLAS_CORETYPE=Haswell (AVX2), where OpenBLAS 0.3.21 itself picks
// Cooperlake (AVX-512) kernels, about 1.7x faster for the learners' updates
// (README "Speed").
std::string blas_description();

}  // namespace seac::agents
