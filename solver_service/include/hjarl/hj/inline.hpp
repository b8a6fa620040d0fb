#pragma once
// Forces inlining of the small functions the solver's inner loop is made of: a call left in the loop
// would stop it from vectorising, and GCC's size heuristics sometimes decline these.
#define HJARL_INLINE [[gnu::always_inline]] inline
