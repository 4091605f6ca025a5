/*
 * quad.h: the stable include path for C users of the repository. The header itself is
 * quad-ffi/include/quad.h (generated, and shipped in quad-ffi's package); this file only
 * forwards to it, so `-Iinclude` keeps working. Not generated: do not add declarations here.
 */
#include "../quad-ffi/include/quad.h"
