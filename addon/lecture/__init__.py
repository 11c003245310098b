# SPDX-License-Identifier: GPL-3.0-or-later
"""The teaching material, numpy and mathutils only like the math it explains:

==============  ===========================================================================
report          every number of the slides for one pick or one drag, by the pipeline's own
                functions, in Blender's conventions or the slides'
markdown        a report as a Markdown document, one section a step of the lecture
text            how numbers, vectors and matrices are written (the panel's and Markdown's)
teapot          the Utah teapot from Newell's Bézier patches, the lecture's own object
==============  ===========================================================================
"""
