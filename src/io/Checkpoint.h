#pragma once
// Checkpoints: what a run needs to continue where it stopped, so that long runs (a 150-strain
// steady-shear average, a million-particle BD run) can be split over jobs with wall-time limits.
//
// Saved: the integrator's clock (completed steps, time, Lees–Edwards strain), the random seed,
// the box, and per particle (in id order) position, image counts, orientation, radius and type.
// Loading requires the run to be set up as the saved one was — same N, seed, box, radii and
// types (radii to 1e-6 relative, so float and double builds can resume each other's files);
// each mismatch is an InvalidArgument naming the value — and then restores positions, images,
// orientations and the clock (Integrator::resumeAt). Because the Brownian noise is keyed by
// (seed, step, particle), the resumed run draws the noise the uninterrupted one would have; it
// reproduces that run up to the rounding of sums whose order depends on when neighbour lists
// and locality sorts were rebuilt.
//
// Not saved: the integrator's parameters (the resuming main builds them), interactor caches
// (rebuilt on the first step), and observables accumulated by the main (its business; e.g.
// SuspensionStress::save).
//
// Format: the text line "stokesian-checkpoint 1\n", then native-endian binary — int64 N,
// uint64 seed, int64 step, double time, double strain, the box (3 doubles lengths, 6 bytes
// periodic x/y/z, sheared, bottom wall, top wall, 2 doubles wall heights), then 3N doubles
// positions, 3N int32 images, 4N doubles orientations (w, x, y, z), N doubles radii, N int32 types.
// saveCheckpoint writes a temporary file and renames it over `fileName`, so a job killed while
// writing leaves the previous checkpoint intact.
#include <string>

namespace stokesian {

class Integrator;
class ParticleData;

void saveCheckpoint(const std::string& fileName, const ParticleData& particles, const Integrator& integrator);
void loadCheckpoint(const std::string& fileName, ParticleData& particles, Integrator& integrator);

}  // namespace stokesian
