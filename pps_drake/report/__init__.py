"""What a reader sees: the paper's reported figures, the tables beside ours, the figures like the paper's,
and each stage's written outputs."""
