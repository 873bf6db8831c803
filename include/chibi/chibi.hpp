#pragma once
/// @file chibi.hpp
/// @brief Umbrella header: everything in chibi's core (no GLM, no renderer).
#include "chibi/error.hpp"
#include "chibi/mesh/traits.hpp"
#include "chibi/mesh/eigen.hpp"
#include "chibi/mesh/soup.hpp"
#include "chibi/skeleton/skeleton.hpp"
#include "chibi/skeleton/templates.hpp"
#include "chibi/mesh/topology.hpp"
#include "chibi/mesh/check.hpp"
