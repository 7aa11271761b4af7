#pragma once
// A scene: the validated, fully defaulted description of one run (cases/*.json plus --set overrides).
// Every algorithm choice lives in `solver`, so a variant is data (docs/architecture.md, "Variants are data").
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace ks {

enum class EosKind { power, tait };
enum class KernelKind { linear, gimp, bspline2, bspline3 };
enum class TransferKind { pic, flip, blend, apic, xpic };
// How the stress becomes nodal force, and the velocity gradient that deforms the particles: with the kernel's
// gradient, or with its moving-least-squares approximation w_ip D_p^-1 (x_i - x_p) of MLS-MPM (Hu et al.
// 2018; APIC and the B-splines only), whose velocity gradient is APIC's C_p.
enum class ForceKind { gradient, mls };
enum class SchemeKind { usf, usl, musl };
// How the step advances the pressure: explicitly from the EOS at the sound speed's time step, or by a
// pressure solve at the flow's (engine/schemes/implicit_pressure.h).
enum class IntegratorKind { explicit_step, implicit_pressure };
enum class DeformationKind { F, F_exp2, J };
enum class StabilizationKind { none, cell_J, pressure_smoothing };
enum class WaveSpeedKind { initial_K, tangent };
enum class InitialState { stress_free, hydrostatic };
enum class RunPolicy { continue_run, stop_at_kick, stop_at_blow_up };
// The analytic or experimental answer a case is measured against (the run's reference metrics):
// column_oscillation: the quarter-wave period 4 H / c of a released column; martin_moyce: Martin &
// Moyce's (1952) surge front for a column of width a and height 2a against the wall x = 0.
enum class ReferenceKind { none, column_oscillation, martin_moyce };

struct MaterialSpec {
  std::string name;
  double density = 1000.0;  // reference density rho0, kg/m^3
  EosKind eos = EosKind::power;
  double K = 0.0;          // low-pressure bulk modulus, Pa; infinite: incompressible ("incompressible")
  double gamma = 7.0;      // power-law exponent
  double C = 0.0894;       // Tait constant
  double viscosity = 0.0;  // Newtonian dynamic viscosity, Pa s

  bool incompressible() const { return std::isinf(K); }
};

struct BodySpec {
  std::string material;
  int material_index = 0;
  std::vector<double> min, max;  // box corners, m
  int particles_per_cell = 2;    // per direction
  InitialState initial_state = InitialState::stress_free;
};

struct SolverSpec {
  KernelKind kernel = KernelKind::bspline2;
  TransferKind transfer = TransferKind::apic;
  double flip_fraction = 0.95;  // blend only: v = a FLIP + (1 - a) PIC
  int xpic_order = 2;           // xpic only: m (m = 1 is PIC)
  ForceKind force = ForceKind::gradient;
  SchemeKind scheme = SchemeKind::usl;
  IntegratorKind integrator = IntegratorKind::explicit_step;
  double pressure_tolerance = 1e-8;   // implicit: the pressure solve's relative residual |r| / |b|
  int pressure_max_iterations = 2000;  // implicit: conjugate-gradient iterations before the solve fails
  double dt_max = 1e-3;                // implicit: the largest step, s
  DeformationKind deformation = DeformationKind::J;
  StabilizationKind stabilization = StabilizationKind::none;
  double small_mass_fraction = 0.0;  // nodes lighter than this fraction of rho0 h^d get no acceleration
  double packing_correction = 0.0;   // beta of stages/packing_correction.h; 0 = off
  bool packing_fill_gaps = false;    // the correction also closes under-filled gaps inside the fluid
  double cell_J_diffusion = 0.0;     // delta of stages/cell_averaged_j.h (cell_J only); 0 = off
  double bulk_viscosity =
      0.0;  // alpha: artificial bulk viscosity alpha rho c_t h (materials/bulk_viscosity.h)
  double cfl = 0.2;  // explicit: on the sound speed (wave_speed); implicit: on the flow speed max |v|
  WaveSpeedKind wave_speed = WaveSpeedKind::tangent;
  std::optional<double> fixed_dt;  // "dt": a number fixes the step; "cfl" picks it from the wave speed
  int sort_interval = 10;          // steps between re-sorts of the particle arrays by cell
};

struct OutputSpec {
  double frame_interval = 0.1;     // s of simulated time between HDF5 particle frames; 0 = none
  int series_interval = 1;         // steps between rows of the per-step series
  int checkpoint_interval = 1000;  // steps between rolling HDF5 checkpoints; 0 = none
  int checkpoints_kept = 5;        // the ring's size (checkpoints pinned by a kick are kept besides)
};

// The probes and the kick detector (probes/, README "Probes and events"): each can be switched off and
// each threshold tuned; the defaults are the documented ones.
struct ProbesSpec {
  bool enabled = true;  // false: the bare engine, no probe runs and no event is written
  RunPolicy policy = RunPolicy::stop_at_blow_up;
  struct SmallMass {
    bool enabled = true;
    double mass_fraction = 0.01;  // "small": below this fraction of a full cell's mass rho0 h^d
    double acceleration_g = 1e5;  // event: |f| / m of a small node above this many g
  } small_mass;
  struct Energy {
    bool enabled = true;
    int window_steps = 200;       // the rise is measured against the lowest E + D of this many steps
    double rise_fraction = 0.02;  // event: E + D rises by this fraction of the initial total energy
  } energy;
  struct FCondition {
    bool enabled =
        false;  // on request: it makes the engine track F for fluids (cost: one 2x2 product a particle)
    double threshold = 1000.0;  // event: max cond(F) passes this
  } f_condition;
  struct GridCrossing {
    bool enabled = true;
    double line_tolerance = 1e-3;  // "on a grid line": within this fraction of h of one
    int region_cells = 10;         // regions are squares (cubes) of this many cells a side
    double burst_fraction = 0.5;   // event: this fraction of a region's particles change cell in one step
  } grid_crossing;
  struct JBounds {
    bool enabled = true;
    double min = 0.7, max = 1.3;  // event: a particle's J leaves [min, max] (or J <= 0)
  } J;
  struct Motion {
    bool enabled = true;
    double speed_factor = 2.0;      // event: max speed above this times sqrt(2 g H)
    double acceleration_g = 200.0;  // event: a particle's acceleration above this many g
  } motion;
  struct Cfl {
    bool enabled = true;
    double threshold = 1.0;  // event: dt c_tangent / h above this (the explicit stability limit)
  } cfl;
  struct PressureNoise {
    bool enabled = true;
    int interval = 100;                   // steps between evaluations (each costs about two steps)
    double checkerboard_threshold = 0.5;  // event: the checkerboard index passes this
  } pressure_noise;
  struct Kick {
    bool enabled = true;
    double acceleration_g = 100.0;          // a quiet, once deformed particle accelerated above this many g
    double strong_acceleration_g = 1000.0;  // any particle accelerated above this many g
    double speed_factor = 3.0;              // any particle faster than this times sqrt(2 g H) is a candidate
    int quiet_window_steps = 200;           // the window over which "quiet" is judged
    double quiet_speed_fraction = 0.1;      // quiet: mean speed over the window below this times sqrt(2 g H)
    int min_particles = 1;                  // a region needs at least this many candidates
    double deformed_grad_v = 20.0;          // "highly deformed earlier": peak |grad v| above this, 1/s
    int refractory_steps = 200;             // after a kick, a region overlapping it is not reported again
    bool explain_impacts = true;            // a region hit by fast arriving fluid is an "impact", not a kick
  } kick;
};

struct Scene {
  std::string name;
  int dimension = 2;                // from the length of domain.size
  std::vector<double> domain_size;  // m
  double cell_size = 0.01;          // m
  std::vector<double> gravity;      // m/s^2
  std::vector<MaterialSpec> materials;
  std::vector<BodySpec> bodies;
  SolverSpec solver;
  double end_time = 1.0;  // s
  ReferenceKind reference = ReferenceKind::none;
  OutputSpec output;
  ProbesSpec probes;
  nlohmann::json resolved;            // the scene as JSON with every default filled in
  std::vector<std::string> warnings;  // accepted values a user should know of (ks::warn prints them)
};

// Reads a scene file, applies `overrides` ("a.b.c=value", value parsed as JSON or else taken as a
// string), validates everything and fills the defaults. Throws SceneError naming the JSON path.
Scene load_scene(const std::filesystem::path& file, const std::vector<std::string>& overrides = {});
Scene parse_scene(const nlohmann::json& document, const std::vector<std::string>& overrides,
                  const std::string& default_name);

const char* to_string(EosKind);
const char* to_string(KernelKind);
const char* to_string(TransferKind);
const char* to_string(ForceKind);
const char* to_string(SchemeKind);
const char* to_string(IntegratorKind);
const char* to_string(DeformationKind);
const char* to_string(StabilizationKind);
const char* to_string(WaveSpeedKind);
const char* to_string(InitialState);
const char* to_string(RunPolicy);
const char* to_string(ReferenceKind);

}  // namespace ks
