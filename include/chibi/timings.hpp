#pragma once
/// @file timings.hpp
/// @brief chibi's one shape for timings: stage name -> wall-clock milliseconds.

#include <chrono>
#include <map>
#include <string>

namespace chibi {

/// @brief Wall-clock milliseconds per named stage (every report of chibi uses this shape).
using Timings = std::map<std::string, double>;

/// @brief Milliseconds since t0.
inline double elapsed_ms(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace chibi
