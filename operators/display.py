# SPDX-License-Identifier: GPL-3.0-or-later
"""How the sidebar shows the slides' numbers, for both of its panels (``panel``'s report and
``lecture``'s steps): the *Lecture Conventions* switch (a WindowManager property, per session,
never saved in a file; ``panel`` registers it), the digits and the icon of a highlighted step."""

CONVENTIONS_PROP = "pickball_lecture_conventions"
DIGITS = 4            # significant digits in the sidebar (the Markdown has lecture.text.DIGITS)
MARK = "RIGHTARROW"   # the icon of a highlighted section


def form(context):
    """The form the numbers take: "lecture" (the slides') while the switch is on, else "blender"."""
    return "lecture" if getattr(context.window_manager, CONVENTIONS_PROP, True) else "blender"
