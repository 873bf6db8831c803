#pragma once
#include "chibi/embed/embed.hpp"  // moved: the embedding is its own stage (embed/)
