# SPDX-License-Identifier: GPL-3.0-or-later
"""The teaching material, numpy and the standard library only, like the math it explains:

==============  ===========================================================================
report          every number of the slides for one pick or one drag, by the pipeline's own
                functions, in Blender's conventions or the slides'
markdown        a report as a Markdown document, one section a step of the lecture
text            how numbers, vectors and matrices are written (Markdown's, the panel's, the
                figures')
teapot          the Utah teapot from Newell's Bézier patches, the lecture's own object
shapes          the shapes the lecture draws, as numpy points: a bounding sphere's outline and a
                box's edges as the ray meets them, the near plane, the barycentric triangles,
                the arcball's rim, arc and axis (world space; the ball's own for the ball)
style           the colours the figures draw with (sRGB), for the viewport's overlays to share,
                and sRGB -> linear
labels          the words the figures and the viewport write beside what they draw, and the
                numbers of each step the panel highlights
marks           what the lecture draws in the viewport of one pick (step by step) and one drag:
                world-space lines, triangles, dots and labels, and the 2D parts of the action
student         a student's exercise file in the viewport: a click's and a drag's steps by its
                functions (Pickball's where they fail), and what they did against Pickball's
exercise        (a package) the lecture as exercises: the ten functions a student writes, the
                template file, the reference, the cases, the hints and the grade as data
==============  ===========================================================================
"""
