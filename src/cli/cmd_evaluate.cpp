// `pupilxt evaluate`: the full n-beam crosstalk simulation of one layout over a condition or an
// envelope, with the per-baseline breakdown; JSON in the format of docs/evaluate.md.
#include <memory>
#include <string>

#include "cli/commands.hpp"
#include "cli/condition_options.hpp"
#include "cli/detector_options.hpp"
#include "cli/progress.hpp"
#include "cli/sky_options.hpp"
#include "pupilxt/assign.hpp"
#include "pupilxt/io.hpp"
#include "pupilxt/catalogue.hpp"
#include "pupilxt/evaluate.hpp"
#include "pupilxt/sky.hpp"

namespace pupilxt::cli {

namespace {

struct EvaluateCommand {
  std::string layout;
  ConditionArguments conditions;
  SamplingArguments sampling;
  SkyArguments sky;            // optional: the calibrated V^2 of this assignment (telescope k on position k)
  DetectorArguments detector;  // optional (--magnitude): the detector's noise and the total error
  std::string json_path, checkpoint_path, images_path, config_path, oifits_path, date = "2027-01-01";
  bool channels = false;       // with the detector: every channel of the band with its own physics
  std::string physical_path;   // the channels' physical conditions (default: the MROI worst case's)
  bool no_curves = false;
  bool quiet = false;
};

// What the flags ask for beyond EvaluateOptions: the observation and the detector.
struct EvaluateInputs {
  EvaluateOptions options;
  AssignOptions observation;
  Detector detector;
  PhysicalConditions physical;
};

// The flags onto the options, every output checked against the inputs before anything is computed.
EvaluateInputs evaluate_inputs(EvaluateCommand& a) {
  EvaluateInputs in;
  EvaluateOptions& o = in.options;
  o.envelope = configured_envelope(a.conditions, a.sampling, a.config_path, o.sampling, "detector",
                                   [&](const std::string& key, const nlohmann::json& value) {
                                     return a.detector.read_config_key(key, value, a.config_path);
                                   });
  o.curves = !a.no_curves;
  o.object_terms = a.sky.given();  // the calibrated closure phases of the assignment
  std::vector<OutputPath> written = checkpoint_outputs(a.checkpoint_path, o.envelope.size());
  written.insert(written.end(), {{"--json", a.json_path}, {"--save-images", a.images_path, true}, {"--oifits", a.oifits_path}});
  check_outputs({{"--layout", layout_file(a.layout).string()}, {"--config", a.config_path}, {"--physical", a.physical_path},
                 {"--conditions", a.conditions.conditions_path}, {"--target", a.sky.target},
                 {"--array", array_file(a.sky.array).string()}},
                written);
  o.layout = resolve_layout_on_any_grid(a.layout, "--layout", &o.name);
  // The observation is checked before minutes of simulation.
  if (!a.oifits_path.empty() && !a.sky.given())
    throw InputError("--oifits", "needs an observation", "--array and --target (and --telescopes) with --oifits");
  if (a.sky.given()) {
    in.observation = a.sky.resolve();
    in.observation.validate(o.layout.beam_count());
    (void)observable_hour_angles(in.observation.array, in.observation.target);
    (void)in.observation.paths.per_telescope(in.observation.array, in.observation.telescopes);
    if (!a.oifits_path.empty()) {
      (void)mjd_at_midnight(a.date, "--date");
      SkyArguments::require_coordinates(in.observation.target, "--oifits");
    }
  }
  in.detector = a.detector.resolve(a.sky.resolution);
  if (in.detector.simulate_pixels) in.options.pixel_detector = in.detector;  // --pixel-detector (docs/detector.md)
  if (a.channels && !a.detector.given())
    throw InputError("--channels", "needs --magnitude", "--magnitude M --channels (the detector's band)");
  if (!a.physical_path.empty() && !a.channels)
    throw InputError("--physical", "needs --channels", "--channels --physical FILE");
  in.physical = a.physical_path.empty() ? PhysicalConditions::mroi_worst_case()
                                        : physical_conditions_from_json(read_json_file(a.physical_path), a.physical_path);
  return in;
}

int run_evaluate(EvaluateCommand& a, const CommandContext& context) {
  const EvaluateInputs in = evaluate_inputs(a);
  const AssignOptions& observation = in.observation;
  const Detector& detector = in.detector;
  const PhysicalConditions& physical = in.physical;
  LayoutEvaluation result;
  EvaluationCalibration calibrated;
  BandError band;
  ObjectBandError object_band;  // the band on the observation's object (--channels with --array/--target)
  return run_verb({context.processes, a.quiet, a.checkpoint_path, ".c*", ""}, [&](const Control& control) {
    result = run(in.options, control);
    if (a.sky.given()) calibrated = calibrate_evaluation(result, observation, control);  // per telescope: simulations
    if (a.channels) band = run(BandOptions{in.options, physical, detector}, control);
    if (a.channels && a.sky.given()) object_band = object_band_error(band, observation);
  }, [&](OutputBatch& outputs) {
    nlohmann::json document = result.to_json();
    if (a.sky.given()) document["calibrated"] = calibrated.to_json();   // docs/assign.md
    std::string noise_report;
    if (a.detector.given()) {
      const LayoutError error = layout_error(result, detector);
      document["detector"] = error.to_json();  // docs/detector.md
      noise_report = error.brief_report();
      if (a.channels) {
        document["detector"]["band"] = band.to_json();
        noise_report += band.brief_report();
        if (a.sky.given()) {
          document["detector"]["band"]["object"] = object_band.to_json();
          noise_report += object_band.brief_report();
        }
      }
    }
    if (!a.json_path.empty()) outputs.stage_json(a.json_path, document);
    if (!a.oifits_path.empty()) {
      const OifitsFile file = oifits_of(calibrated.detail, observation, a.date);
      outputs.stage(a.oifits_path, oifits_bytes(a.oifits_path, file));
    }
    if (!a.images_path.empty())
      outputs.stage_folder(a.images_path, [&](const std::string& folder) { write_evaluation_images(result, folder); });
    return result.brief_report() + (a.sky.given() ? calibrated.brief_report() : "") + noise_report;
  });
}

}  // namespace

void add_evaluate_command(CLI::App& app, CommandContext& context) {
  auto a = std::make_shared<EvaluateCommand>();
  CLI::App* cmd = app.add_subcommand("evaluate", "Full n-beam crosstalk simulation of one layout, per baseline");
  add_layout_flag(*cmd, a->layout, "0,3,9,11,16");
  add_envelope_flags(*cmd, a->conditions, a->sampling, a->config_path, kDetectorConfigKeys);
  add_json_flag(*cmd, a->json_path, "result", "evaluate");
  cmd->add_option("--checkpoint", a->checkpoint_path, "save finished bins to FILE.c<condition>; rerun to resume");
  cmd->add_option("--save-images", a->images_path, "write FITS pictures of the first realisation and the curves here");
  a->sky.add_to(*cmd, false);
  a->detector.add_to(*cmd);
  cmd->add_flag("--channels", a->channels, "with --magnitude: every channel of the band simulated with its own physics (docs/detector.md)");
  cmd->add_option("--physical", a->physical_path, "with --channels: the physical conditions (a `conditions --config` file; default the MROI worst case's)");
  add_oifits_flags(*cmd, a->oifits_path, a->date, "with --array and --target: the calibrated V^2", "assign");
  cmd->add_flag("--no-curves", a->no_curves, "skip the V^2 curve over all spatial frequencies");
  add_quiet_flag(*cmd, a->quiet);
  cmd->callback([a, &context] { context.exit_status = run_evaluate(*a, context); });
}

}  // namespace pupilxt::cli
