"""The specification of the engine: stream records, fixed point, the fragment stage, its bounds."""
