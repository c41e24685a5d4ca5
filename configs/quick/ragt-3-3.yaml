# RAGT-3/3 trained from scratch in minutes on a CPU: the paper's model with the main job's recipe
# (recipe.yaml; why each choice: docs/recipes.md). What scripts/main_job.sh trains.
base: [../ragt-3-3.yaml, recipe.yaml]
