"""The tracking residuals trained on the reference bank's train split, chosen on its validation
split and scored on its test split beside the analytic and adaptive controllers."""
