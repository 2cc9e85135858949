#pragma once
// Checkpoints: what a run needs to continue where it stopped, so that long runs (a 150-strain
// steady-shear average, a million-particle BD run) can be split over jobs with wall-time limits.
//
// Saved: the integrator's clock (completed steps, time, Lees–Edwards strain) and dt, kT, η, γ̇;
// the random seed; the box; per particle (in id order) position, image counts, orientation,
// velocity and angular velocity of the last step (lubrication reads them), radius and type; and
// the caller's `userData` (its accumulated observables, the sizes of its output files: whatever
// must be restored together with the particles).
//
// Loading requires the run to be set up as the saved one was — same N, seed, box, radii and
// types (radii to 1e-6 relative, so float and double builds can resume each other's files) —
// and throws InvalidArgument naming the mismatching value otherwise. A different dt, kT, η or γ̇
// is allowed (a run may continue with another time step) and logged as a warning. It then
// restores positions, images, orientations, velocities and the clock (Integrator::resumeAt) and
// returns the userData. Because the Brownian noise is keyed by (seed, step, particle), the
// resumed run draws the noise the uninterrupted one would have and reproduces that run up to the
// rounding of sums without a fixed order (atomic accumulation on the GPU or over several CPU
// threads); on one CPU thread, bit for bit.
//
// Not saved: interactor caches (neighbour lists, factorisations: rebuilt on the first step).
//
// Format (version 2): the text line "stokesian-checkpoint 2\n", then binary in the writer's byte
// order, marked by uint32 0x01020304: int64 N, uint64 seed, int64 step, doubles time, strain,
// dt, kT, η, γ̇; the box as 3 doubles (lengths), 6 uint8 (periodic x, y, z, sheared, bottom
// wall, top wall), 2 doubles (wall heights, 0 without walls); 3N doubles positions, 3N int32
// images, 4N doubles orientations (w, x, y, z), 3N doubles velocities, 3N doubles angular
// velocities, N doubles radii, N int32 types; uint64 length and the bytes of userData; nothing
// after. saveCheckpoint writes `fileName`.partial and renames it over `fileName`, so a job
// killed while writing leaves the previous checkpoint intact.
#include <string>

namespace stokesian {

class Integrator;
class ParticleData;

void saveCheckpoint(const std::string& fileName, const ParticleData& particles, const Integrator& integrator,
                    const std::string& userData = "");
// Returns the userData saved with the checkpoint.
std::string loadCheckpoint(const std::string& fileName, ParticleData& particles, Integrator& integrator);

}  // namespace stokesian
