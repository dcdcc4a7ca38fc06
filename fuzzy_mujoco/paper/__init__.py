"""The maths of Boulkroune et al. (2009), one module per idea, named after the paper's symbols."""
