// An 8-dimensional Sobol sequence with Owen scrambling, for the true light
// field's sub-samples (light_field.h): dimensions 1-4 pick the ray in the
// cell, 5-8 its first scattering vertex's light sample and bounce.
//
// Direction numbers: Joe & Kuo, "Constructing Sobol sequences with better
// two-dimensional projections", SIAM J. Sci. Comput. 30 (2008), file
// new-joe-kuo-6.21201, dimensions 1 to 8 (dimension 1 is van der Corput).
// Points are in Gray-code order, as in Joe & Kuo's own generator, so the
// unscrambled sequence starts 0, 1/2, (3/4, 1/4, 1/4, 1/4), ...
//
// Scrambling: the hash-based nested uniform (Owen) scramble of Burley,
// "Practical Hash-based Owen Scrambling", JCGT 9(4), 2020: each dimension's
// 32-bit value gets its bits flipped, each bit by a hash of the bits above it
// and the seed. It keeps the net's stratification (every prefix of 2^m points
// still puts one point in each of the 2^m elementary intervals of each
// dimension) and makes each point uniformly distributed, so independent
// seeds give independent, unbiased estimates: the variance of their mean is
// then measurable from their spread (randomised quasi-Monte Carlo).
//
// Debian's libgsl (gsl_qrng_sobol) and Boost.Random (boost::random::sobol)
// give unscrambled Sobol points only; the scramble is the part that matters
// here, and eight dimensions of direction numbers are a few lines.
#pragma once

#include <array>
#include <cstdint>

namespace nfp::acquisition {

inline constexpr int kSobolDimensions = 8;

// The unscrambled point `index` (Gray-code order) as 32-bit fixed point:
// value / 2^32 in [0, 1).
std::array<uint32_t, kSobolDimensions> SobolPoint32(uint32_t index);

// Burley's nested uniform scramble of a 32-bit fixed-point coordinate.
uint32_t OwenScramble(uint32_t x, uint32_t seed);

// Point `index` of the sequence scrambled with `seed` (one independent
// scramble per dimension, derived from it), in [0, 1)^8.
std::array<double, kSobolDimensions> ScrambledSobol(uint32_t index, uint64_t seed);

}  // namespace nfp::acquisition
