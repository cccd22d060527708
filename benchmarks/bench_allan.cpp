// placeholder: being written
#include <benchmark/benchmark.h>
