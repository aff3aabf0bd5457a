// What libcylcast.so exports: the public API only; everything else is hidden.
#pragma once

#define CYLCAST_API __attribute__((visibility("default")))
