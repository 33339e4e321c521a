// instructions/: the data the agent learns from. Expert planner over OpenFly's lattice,
// landmark selection, the instruction writer, the tokenizer and the data set builder; uses the
// simulator directly, never agent/. (Headers arrive with the data set issue.)
#pragma once
