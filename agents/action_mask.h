// Available-action masks in the learners (internal to seac::agents): rows
// of `n` bytes, 1 = available, one row per agent and state (the layout of
// sim::Env::action_mask). nullptr stands for "every action available"
// wherever a row pointer is taken.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>

namespace seac::agents {

// Throws std::runtime_error (prefixed by `what`) unless each of `rows` rows
// of `n` bytes is 0 / 1 with at least one 1. `agents` names the row: row r
// is env (first_row + r) / agents, agent r % agents. Allocates nothing
// unless it throws.
inline void check_mask_rows(const std::uint8_t* mask, long rows, int n, int agents, const char* what,
                            long first_row = 0) {
  for (long r = first_row; r < first_row + rows; ++r) {
    const std::uint8_t* m = mask + (r - first_row) * n;
    int available = 0;
    for (int j = 0; j < n; ++j) {
      if (m[j] > 1)
        throw std::runtime_error(std::string(what) + ": action mask byte " + std::to_string(m[j]) + " of env " +
                                 std::to_string(r / agents) + ", agent " + std::to_string(r % agents) +
                                 " is not 0 or 1");
      available += m[j];
    }
    if (available == 0)
      throw std::runtime_error(std::string(what) + ": env " + std::to_string(r / agents) + ", agent " +
                               std::to_string(r % agents) + " has no available action (an all-zero action mask)");
  }
}

// Whether each of `rows` rows of `n` bytes is 0 / 1 with at least one 1
// (for stored masks read back from a file).
inline bool valid_mask_rows(const std::uint8_t* mask, long rows, int n) {
  for (long r = 0; r < rows; ++r) {
    int available = 0;
    for (int j = 0; j < n; ++j) {
      if (mask[r * n + j] > 1) return false;
      available += mask[r * n + j];
    }
    if (available == 0) return false;
  }
  return true;
}

// The number of available actions of a row (n for nullptr).
inline int count_available(const std::uint8_t* m, int n) {
  if (!m) return n;
  int c = 0;
  for (int j = 0; j < n; ++j) c += m[j] != 0;
  return c;
}

// The index of the k-th available action (0-based) of a row; k for nullptr.
inline int kth_available(const std::uint8_t* m, int n, int k) {
  if (!m) return k;
  for (int j = 0; j < n; ++j)
    if (m[j] && k-- == 0) return j;
  return n - 1;  // unreachable for k < count_available
}

// The first index of the largest value among the available entries of a row.
inline int masked_argmax(const float* v, const std::uint8_t* m, int n) {
  int k = -1;
  for (int j = 0; j < n; ++j)
    if ((!m || m[j]) && (k < 0 || v[j] > v[k])) k = j;
  return k < 0 ? 0 : k;
}

}  // namespace seac::agents
