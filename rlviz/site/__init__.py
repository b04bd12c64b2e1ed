"""The static HTML site of the executed lessons (``python -m rlviz.site``).

:mod:`rlviz.site.pages` renders each lesson's saved outputs to a page, with
its animations playing and its live widgets replaced by their figures;
:mod:`rlviz.site.typesetter` ships MathJax with the site, so that the pages
need no network.
"""

from rlviz.site.pages import LessonPage, build_site, lesson_notebooks, lesson_title, main, render_lesson

__all__ = ["LessonPage", "build_site", "lesson_notebooks", "lesson_title", "main", "render_lesson"]
