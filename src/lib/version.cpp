// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#include <idmatte/idmatte.h>

namespace idmatte {
const char* version() { return IDMATTE_VERSION_STRING; }
}  // namespace idmatte
