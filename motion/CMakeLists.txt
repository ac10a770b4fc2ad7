# motion/: body model, mocap import, motion primitives, policies and search (inhabit_motion) arrive with the motion issues.
