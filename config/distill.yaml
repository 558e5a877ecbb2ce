# `curb distill` (curb/learning/distillation.hpp, docs/learning.md "The distilled model"):
# g's dense student, trained on g's own free-logits of the planner's candidates.
epochs: 6                  # passes over the training windows' (demonstration, slice) maps
batch_slices: 16           # maps per gradient step (each with its ~92 teacher poses)
learning_rate: 0.001       # Adam
logit_clip_abs: 8.0        # g's logits clipped to +-8 before the loss
huber_delta: 1.0           # Huber loss transition, logits
teacher_batch_size: 128    # pairs per forward pass of g while labelling
initialise_from_dense: true  # start from the trained dense model's weights
torch_threads: 1
bilinear_position: true    # read a pose's logit bilinearly between cell centres (g's changes within a cell)
boundary_weight: 4.0       # poses near g's threshold weigh up to 1 + 4 in the loss ...
boundary_width_logit: 1.5  # ... within a Gaussian of this width around it
false_free_weight: 2.0     # and twice again where g constrains and the student is more lenient
agreement_demos: 250       # validation demonstrations whose poses measure the agreement with g
