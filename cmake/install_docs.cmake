# SPDX-License-Identifier: Apache-2.0
# The man page and the shell completions, installed beside the tool by
# `cmake --install`. Generated from the tool's help by tools/generate/man.py.
# Self-contained (its own GNUInstallDirs include and guard), so that it does not
# depend on where the other install() rules live.
include_guard(GLOBAL)
include(GNUInstallDirs)
install(FILES ${PROJECT_SOURCE_DIR}/docs/man/meshpost.1
        DESTINATION ${CMAKE_INSTALL_MANDIR}/man1 COMPONENT meshpost_docs)
install(FILES ${PROJECT_SOURCE_DIR}/share/completions/meshpost.bash
        DESTINATION ${CMAKE_INSTALL_DATADIR}/bash-completion/completions
        RENAME meshpost COMPONENT meshpost_docs)
install(FILES ${PROJECT_SOURCE_DIR}/share/completions/_meshpost
        DESTINATION ${CMAKE_INSTALL_DATADIR}/zsh/site-functions COMPONENT meshpost_docs)
