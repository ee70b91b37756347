"""The RTL driven by the model's fragment streams, in every engine, and the frames compared."""
