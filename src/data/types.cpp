// (types.hpp is header-only; this unit keeps the library non-empty until the
// readers land.)
#include "data/types.hpp"
