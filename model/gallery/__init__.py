"""The paper's figures, rendered and shown side by side with their references."""
