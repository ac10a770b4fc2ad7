#pragma once
// Evaluation of interactions and sequences (paper Tables 2-3, reference §8): foot contact,
// penetration of the body's vertices into the objects, success and compute per second of motion.
#include <inhabit/geometry/procedural.hpp>
#include <inhabit/motion/interaction.hpp>
#include <inhabit/motion/sequence.hpp>

#include <filesystem>
#include <string>
#include <vector>

namespace inhabit::motion {

/// Penetration per frame: Σ |min(SDF, 0)| over the body's vertices [m] (object + floor), and the
/// same scaled by 10,475 / our vertex count so it reads like the paper's SMPL-X numbers.
struct PenetrationStats {
    double mean = 0, max = 0;             ///< over frames, our vertices
    double mean_smplx = 0, max_smplx = 0; ///< scaled to SMPL-X's vertex count
};
PenetrationStats motion_penetration(const BodyModel& body,
                                    const std::vector<const geometry::SdfGrid*>& objects,
                                    const Motion& motion);

struct InteractionEvalOptions {
    geometry::Action action = geometry::Action::sit;
    int starts_per_object = 4;
    double hold_seconds = 2.0;
    StartSampling start;
    InteractionSearchOptions settle = InteractionSearchOptions::settle();
    InteractionSearchOptions stand = InteractionSearchOptions::stand_up();
    double success_distance = kInteractionSuccessDistance; ///< [m] at the end of sitting down
    double stand_success_distance = 0.25;                  ///< [m] the same at the end of standing up
    double stand_distance = 0.6;                           ///< [m] the stand-up point in front of the seat
    std::uint64_t seed = 11;
};

struct InteractionEvalRow {
    std::string name;
    int episodes = 0, objects = 0;
    double time = 0;    ///< [s] motion of sitting (lying) down and standing up, the hold excluded
    double contact = 0; ///< reference §8 foot contact over the whole motion
    PenetrationStats penetration;
    double success = 0;        ///< sat (lay) down: final mean goal-marker distance < success_distance
    double seated = 0;         ///< the pelvis ended within 0.15 m (xy) and 0.1 m (height) of the goal pelvis
    double stand_success = 0;  ///< then stood up within the stand-up search's stop distance
    double final_distance = 0; ///< [m] mean goal-marker distance at the end of sitting down
    double compute_per_motion_second = 0;
};

/// Objects for the protocol: parametric pieces of unseen seeds, plus real models from an asset
/// folder (INDEX.tsv; empty or missing: none) of the kinds that afford the action.
std::vector<InteractionObject> evaluation_objects(const BodyModel& body, geometry::Action action,
                                                  int parametric, const std::filesystem::path& assets,
                                                  int real, const GoalPoses* poses = nullptr,
                                                  std::uint64_t seed = 90001);

InteractionEvalRow evaluate_interaction(const InteractionPolicy& policy,
                                        const std::vector<InteractionObject>& objects,
                                        const InteractionEvalOptions& options, const std::string& name);

struct SequenceEvalOptions {
    int rooms = 10;
    std::uint64_t first_seed = 910001; ///< unseen rooms
    geometry::ProceduralRoomConfig room;
    SequenceOptions sequence;
    double hold_seconds = 2.0;
    std::uint64_t seed = 13;
};

struct SequenceEvalRow {
    std::string name;
    int sequences = 0;
    double activities = 0; ///< mean per sequence
    double time = 0;       ///< [s] mean motion length
    double contact = 0;
    double in_navmesh = 0; ///< frames of walking stages with all four foot joints on the tight navmesh
    PenetrationStats penetration;
    double finished = 0;                ///< sequences that ran every activity (no walk failed to arrive)
    double complete = 0;                ///< sequences whose every stage reached its goal
    double sat = 0, lay = 0, stood = 0; ///< of the sit / lie / stand-up stages, those that reached theirs
    double compute_per_motion_second = 0;
};

/// The teaser's kind of sequence in each room: walk to and sit on up to two seats in turn (sit,
/// hold, stand up), then lie down on a bed or sofa if there is one.
SequenceEvalRow evaluate_sequences(const ActivityModels& models, const SequenceEvalOptions& options,
                                   const std::string& name);

} // namespace inhabit::motion
